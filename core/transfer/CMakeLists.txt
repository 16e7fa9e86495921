# The transfer engine (paper sections 3.3, 5.1, 5.2): pair geometry cached at scene load, seeds
# documents, projection basis search, projective-depth transfer, the all-seeds variant, the
# epipolar-intersection baseline, fusion and the transfer report.
sv_add_library(sv_transfer
  SOURCES scene_geometry.cc seeds.cc fusion.cc transfer.cc method_all_seeds.cc method_paper.cc
          report.cc
  DEPS sv_geometry sv_scene sv_util Eigen3::Eigen nlohmann_json::nlohmann_json)

# Evaluation helpers for tests and benchmarks only (ground-truth cameras, VGG files read directly,
# error statistics): never used by the pipeline itself.
sv_add_library(sv_transfer_eval
  SOURCES eval/evaluation.cc
  DEPS sv_transfer sv_geometry sv_scene sv_vgg sv_util Eigen3::Eigen)
