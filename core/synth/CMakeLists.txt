# Synthetic piecewise-planar scenes with exact ground truth (worlds, textures, exact-visibility
# CPU rendering, visible points and edges, novel views, ground-truth files, VGG fixtures).
sv_add_library(sv_synth
  SOURCES texture.cc world.cc cameras.cc raster.cc visibility.cc synth.cc vgg_fixture.cc
          reference_warp.cc tjunctions.cc
  DEPS sv_scene sv_codec sv_util Eigen3::Eigen opencv_core opencv_imgproc
       nlohmann_json::nlohmann_json)
