sv_add_test(util_test SOURCES parallel_test.cc DEPS sv_util)
