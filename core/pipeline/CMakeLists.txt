# The per-request chain (paper sections 4-5): seeds document -> transfer -> oriented epipoles,
# T-junctions, painter's order and culling -> render plan -> GL -> overlays -> codec, and the
# render report. The one library that knows every engine module; the CLI and the server use it.
sv_add_library(sv_pipeline
  SOURCES novel_view.cc render_novel_view.cc
  DEPS sv_transfer sv_matching sv_mesh sv_plan sv_render sv_codec sv_scene sv_util Eigen3::Eigen
       nlohmann_json::nlohmann_json opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d)
