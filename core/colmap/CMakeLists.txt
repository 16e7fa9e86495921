# COLMAP sparse models (text and binary) read, validated and written; the scene importer.
sv_add_library(sv_colmap
  SOURCES colmap_model.cc colmap_import.cc
  DEPS sv_scene sv_photos sv_util Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core
       opencv_imgproc)
