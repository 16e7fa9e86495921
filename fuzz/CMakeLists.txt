# Fuzz targets (issue 19): one libFuzzer entry point per parser of untrusted input, each with a
# committed seed corpus in corpus/<name>/ (fuzz/README.md). With SPARSEVIEW_FUZZ (clang; the
# "fuzz" and "sanitize" presets) each is a libFuzzer executable build/.../fuzz/sv_fuzz_<name>;
# otherwise replay_main.cc makes it a plain program that runs its corpus. Either way the corpus
# replay is the test fuzz.<name> (label "fuzz": ctest -L fuzz).
find_package(Boost 1.74 REQUIRED)
set(SV_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# sv_add_fuzzer(<name> DEPS ...): fuzz/<name>_fuzz.cc -> sv_fuzz_<name>, test fuzz.<name>.
function(sv_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(target sv_fuzz_${name})
  if(SPARSEVIEW_FUZZ)
    add_executable(${target} ${name}_fuzz.cc)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    # -runs=0: execute the corpus, no mutations (nothing is written into it).
    set(replay ${target} -runs=0 ${SV_FUZZ_CORPUS}/${name})
  else()
    add_executable(${target} ${name}_fuzz.cc replay_main.cc)
    target_link_libraries(${target} PRIVATE sv_test_code)
    set(replay ${target} ${SV_FUZZ_CORPUS}/${name})
  endif()
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} sv_warnings)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_test(NAME fuzz.${name} COMMAND ${replay})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  add_dependencies(sv_fuzzers ${target})
endfunction()

add_custom_target(sv_fuzzers)  # cmake --build <dir> --target sv_fuzzers: all of them.
sv_add_fuzzer(scene_json DEPS sv_scene)
sv_add_fuzzer(request_body DEPS sv_http sv_transfer sv_views sv_scene Boost::headers)
sv_add_fuzzer(view_spec DEPS sv_views)
sv_add_fuzzer(scene_tar DEPS sv_http Boost::headers)
sv_add_fuzzer(vgg_table DEPS sv_vgg)
sv_add_fuzzer(vgg_tracks DEPS sv_vgg)
sv_add_fuzzer(colmap_text DEPS sv_colmap)
sv_add_fuzzer(colmap_binary DEPS sv_colmap)
sv_add_fuzzer(http_head DEPS sv_http Boost::headers)
sv_add_fuzzer(image DEPS sv_photos sv_codec sv_scene)
