add_library(sv_vgg_fixture STATIC vgg_fixture.cc)
target_link_libraries(sv_vgg_fixture PUBLIC sv_scene opencv_core opencv_imgcodecs opencv_imgproc
                      PRIVATE sv_warnings)

# The importer against Merton and synthetic VGG files, and `sparseview import` (runs the CLI).
sv_add_test(vgg_test SOURCES vgg_import_test.cc vgg_cli_test.cc vgg_synth_test.cc
            DEPS sv_vgg sv_vgg_fixture sv_synth sv_util nlohmann_json::nlohmann_json)
