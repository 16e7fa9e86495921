add_library(sv_vgg_fixture STATIC vgg_fixture.cc)
target_link_libraries(sv_vgg_fixture PUBLIC sv_scene opencv_core opencv_imgcodecs opencv_imgproc
                      PRIVATE sv_warnings)

sv_add_test(vgg_import_test SOURCES vgg_import_test.cc DEPS sv_vgg sv_vgg_fixture)
sv_add_test(vgg_cli_test SOURCES vgg_cli_test.cc DEPS sv_vgg_fixture sv_util nlohmann_json::nlohmann_json)
add_dependencies(vgg_cli_test sparseview)  # The test runs the executable.
sv_add_test(vgg_synth_test SOURCES vgg_synth_test.cc DEPS sv_vgg sv_synth)
