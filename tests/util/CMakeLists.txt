sv_add_test(util_test SOURCES parallel_test.cc json_text_test.cc DEPS sv_util nlohmann_json::nlohmann_json)
