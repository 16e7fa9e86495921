# Helpers that every module, test and benchmark goes through, so flags live in one place.

add_library(sv_warnings INTERFACE)
target_compile_options(sv_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
if(SPARSEVIEW_WERROR)
  target_compile_options(sv_warnings INTERFACE -Werror)
endif()

# The test and fuzz-replay programs' own sources: SPARSEVIEW_TEST_OPT (-Og) in optimized builds.
add_library(sv_test_code INTERFACE)
target_compile_options(sv_test_code INTERFACE
  $<$<CONFIG:RelWithDebInfo,Release,MinSizeRel>:${SPARSEVIEW_TEST_OPT}>)

# sv_add_library(<name> SOURCES ... [DEPS public...] [PRIVATE_DEPS ...])
# One core module = one static library; headers are included from the project root
# ("core/scene/scene.h").
function(sv_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE sv_warnings ${ARG_PRIVATE_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# sv_add_test(<name> SOURCES ... [DEPS ...]) — a GoogleTest binary in build/tests/, each case
# registered with CTest. Tests find real data through $SPARSEVIEW_DATA (default: the CMake cache
# variable) and the CLI through $SPARSEVIEW_BIN (default: the built build/bin/sparseview).
function(sv_add_test name)
  # RUN_SERIAL: ctest runs these tests with no other test beside them (timing-sensitive checks).
  cmake_parse_arguments(ARG "RUN_SERIAL" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} sv_testing GTest::gtest GTest::gmock GTest::gtest_main sv_warnings
                        sv_test_code)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # CLI tests run the real executable: build it first. Its path and the data directory are
  # compiled into sv_testing (gtest_discover_tests cannot pass a list of environment variables).
  add_dependencies(${name} sparseview)
  set(serial FALSE)
  if(ARG_RUN_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL ${serial})
endfunction()

# sv_add_benchmark(<name> SOURCES ... [DEPS ...]) — a Google Benchmark binary in build/bin/.
function(sv_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark sv_warnings)
endfunction()
