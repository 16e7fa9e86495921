# Guided matching along epipolar lines: densifies a scene's correspondences at import (corners of
# one view found in the views that have no match for them), so meshes can use more corners.
sv_add_library(sv_matching
  SOURCES guided_matching.cc warped_window.cc
  DEPS sv_transfer sv_geometry sv_scene sv_util Eigen3::Eigen opencv_core opencv_imgproc
       nlohmann_json::nlohmann_json)
