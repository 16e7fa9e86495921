# Tests of the synthetic ground-truth generator (core/synth).
sv_add_test(synth_world_test SOURCES world_test.cc texture_test.cc DEPS sv_synth)
sv_add_test(synth_raster_test SOURCES raster_test.cc reference_warp_test.cc DEPS sv_synth)
sv_add_test(synth_views_test SOURCES views_test.cc cameras_test.cc DEPS sv_synth)
sv_add_test(synth_io_test SOURCES io_test.cc vgg_fixture_test.cc DEPS sv_synth sv_scene opencv_imgcodecs)
sv_add_test(synth_cli_test SOURCES cli_test.cc DEPS sv_synth sv_scene)
add_dependencies(synth_cli_test sparseview)  # The test runs the executable.
