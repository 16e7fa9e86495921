sv_add_test(mesh_test
  SOURCES tessellation_test.cc order_test.cc oriented_epipole_test.cc plan_quality_test.cc
          group_alignment_test.cc decal_points_test.cc planar_groups_test.cc
  DEPS sv_mesh opencv_imgproc)
add_library(sv_mesh_testing STATIC mesh_fixture.cc)
target_link_libraries(sv_mesh_testing PUBLIC sv_mesh sv_synth opencv_imgproc opencv_imgcodecs PRIVATE sv_warnings)
sv_add_test(mesh_scene_test SOURCES visibility_scene_test.cc photo_consistency_test.cc
            DEPS sv_mesh_testing)
# The same per-pixel check with the transfer engine (issue 3) placing the vertices from noisy seeds.
sv_add_test(mesh_visibility_transfer_test SOURCES visibility_scene_test.cc DEPS sv_mesh_testing sv_transfer)
target_compile_definitions(mesh_visibility_transfer_test PRIVATE SV_MESH_WITH_TRANSFER)
