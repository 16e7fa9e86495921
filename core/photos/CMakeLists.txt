# Scenes from plain photographs (issue 15): SIFT seed geometry, corners and segments, corners
# matched along epipolar lines, tracks, edges; seeds from a photo that is not in the scene.
sv_add_library(sv_photos
  SOURCES photo_io.cc features.cc corners.cc corner_matching.cc tracks.cc edges.cc
          photo_import.cc photo_seeds.cc
  DEPS sv_scene sv_geometry sv_vgg sv_matching sv_util sv_codec Eigen3::Eigen
       nlohmann_json::nlohmann_json
       opencv_core opencv_imgproc opencv_features2d opencv_calib3d)
