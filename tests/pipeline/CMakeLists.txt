# The whole chain against ground truth (synthetic scenes, Merton) and `sparseview render` (the
# real_data cases import Merton with `sparseview import`); the GL cases run once per backend
# (EGL, OSMesa) on Mesa llvmpipe in CI.
sv_add_test(pipeline_test
  SOURCES novel_view_test.cc real_data_test.cc render_cli_test.cc plan_visibility_test.cc
          helper_views_test.cc
  DEPS sv_pipeline sv_synth sv_mesh_testing opencv_imgproc opencv_imgcodecs
       nlohmann_json::nlohmann_json)
