include(GoogleTest)

# Shared test support (data paths, seeded randomness, temporary directories, running the CLI).
add_library(sv_testing STATIC testing/testing.cc)
target_include_directories(sv_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sv_testing PUBLIC GTest::gtest PRIVATE sv_warnings)
target_compile_definitions(sv_testing PRIVATE SV_DEFAULT_DATA_DIR="${SPARSEVIEW_DATA}"
                                              SV_DEFAULT_BIN="$<TARGET_FILE:sparseview>")

# One folder per core module, mirroring core/.
foreach(module IN ITEMS util scene synth vgg geometry transfer matching plan mesh render codec eval pipeline
                       server)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
foreach(module IN ITEMS views movie js)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(photos)  # Issue 15: scenes from photos alone.
add_subdirectory(colmap)  # Issue 15: COLMAP models.

# Deployment files and scale-out (deploy/; not a core module).
add_subdirectory(deploy)

# Benchmark commands run end to end (bench/; issue 17's speed-against-error report).
add_subdirectory(bench)
