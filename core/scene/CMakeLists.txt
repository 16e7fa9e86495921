sv_add_library(sv_scene
  SOURCES scene.cc scene_io.cc scene_dir_writer.cc
  DEPS sv_util sv_codec opencv_core nlohmann_json::nlohmann_json)
