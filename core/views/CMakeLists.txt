# Novel views without hand-made seeds (paper sections 6-7): view specifications (between two
# views directly or rectified, blends, cameras at a pose, orbits), the self-calibration they need
# (focal lengths and a metric reconstruction) and the seeds documents they become.
sv_add_library(sv_views
  SOURCES view_spec.cc metric_bundle.cc self_calibration.cc view_seeds.cc camera_path.cc
  DEPS sv_pipeline sv_transfer sv_geometry sv_scene sv_util Eigen3::Eigen
       nlohmann_json::nlohmann_json
  PRIVATE_DEPS opencv_core opencv_calib3d)
