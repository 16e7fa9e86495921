# Importer for the Oxford VGG multi-view data sets.
sv_add_library(sv_vgg
  SOURCES vgg_text.cc vgg_import.cc
  DEPS sv_scene sv_codec sv_util opencv_core Eigen3::Eigen)
