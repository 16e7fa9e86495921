# COLMAP sparse models (core/colmap): round trip against a synthetic scene's true cameras, text
# against binary, corrupt models, and the command line.
sv_add_test(colmap_test SOURCES colmap_test.cc DEPS sv_colmap sv_synth opencv_imgcodecs)
add_dependencies(colmap_test sparseview)
