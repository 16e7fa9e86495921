# Sanitizers and fuzzing for every target (issue 19; CMakePresets.json "sanitize" and "fuzz").
#   SPARSEVIEW_SANITIZE=address,undefined  -fsanitize=... on every compile and link, errors fatal
#                                          (-fno-sanitize-recover: a UBSan report fails the test).
#   SPARSEVIEW_FUZZ=ON                     clang only: coverage instrumentation for libFuzzer
#                                          (-fsanitize=fuzzer-no-link) on everything, and the
#                                          fuzz/ targets linked with -fsanitize=fuzzer.
set(SPARSEVIEW_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as for -fsanitize= (e.g. address,undefined); empty: none")
option(SPARSEVIEW_FUZZ "Build fuzz/ as libFuzzer executables (clang); off: corpus replays" OFF)

if(SPARSEVIEW_SANITIZE)
  add_compile_options(-fsanitize=${SPARSEVIEW_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SPARSEVIEW_SANITIZE} -fno-sanitize-recover=all)
endif()
if(SPARSEVIEW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPARSEVIEW_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14, or use "
                        "the \"fuzz\" preset (cmake --preset fuzz)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
