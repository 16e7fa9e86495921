# Tessellation and occlusion (paper sections 4 stages 3-5, 5.3, 5.4): the Constrained Delaunay
# triangulation of each source view (CGAL, exact constructions so crossing constraints are split
# exactly), the visibility-compatible order from the oriented epipole, back-face culling,
# T-junction recovery and the render plan handed to the renderer.
find_package(CGAL REQUIRED)
sv_add_library(sv_mesh
  SOURCES tessellation.cc oriented_epipole.cc visibility_order.cc triangle_homography.cc
          tjunction.cc plan_builder.cc photo_consistency.cc planar_groups.cc group_alignment.cc
          decal_points.cc
  DEPS sv_scene sv_plan sv_util Eigen3::Eigen opencv_core opencv_imgproc
  PRIVATE_DEPS CGAL::CGAL)
