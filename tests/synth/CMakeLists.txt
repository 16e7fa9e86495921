# Tests of the synthetic ground-truth generator (core/synth).
sv_add_test(synth_test
  SOURCES world_test.cc texture_test.cc raster_test.cc reference_warp_test.cc views_test.cc
          cameras_test.cc io_test.cc vgg_fixture_test.cc cli_test.cc
  DEPS sv_synth sv_scene opencv_imgcodecs)
