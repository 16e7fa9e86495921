cmake_minimum_required(VERSION 3.25)
project(sparseview VERSION 0.1.0 LANGUAGES C CXX)

# Image synthesis from a sparse set of uncalibrated views, served over HTTP.
# Layout: core/<module>/ is one module and one library target (sv_<module>); server/ holds the
# sparseview executable; tests/ mirrors core/; bench/ holds the benchmarks.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ccache when present (SPARSEVIEW_CCACHE=OFF to build without): paths are hashed relative to the
# source tree (a second checkout reuses the cache for non-unity builds; the unity sources name the
# clone's absolute path, so there only the same directory hits). Depend mode takes the headers
# from the compiler's -MD output instead of running the preprocessor first: a miss then costs
# about 2% on top of the compile instead of 15-60% (a unity source preprocessed twice).
option(SPARSEVIEW_CCACHE "Compile through ccache when it is installed" ON)
find_program(SPARSEVIEW_CCACHE_PROGRAM ccache)
if(SPARSEVIEW_CCACHE AND SPARSEVIEW_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(sv_launcher env CCACHE_DEPEND=true CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=true
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
      ${SPARSEVIEW_CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${sv_launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${sv_launcher})
endif()

# Build time (issue 19, bench/build_time.sh): unity builds put each target's sources into a few
# translation units, which parse the heavy headers (Eigen, OpenCV, nlohmann-json, CLI11, Beast,
# GoogleTest) and instantiate their templates once per batch instead of once per file;
# RelWithDebInfo keeps line tables only (-g1: backtraces, perf and gdb line numbers, no variable
# or type info), which is cheaper to generate and link than full -g.
option(SPARSEVIEW_UNITY "Unity build (fewer, larger translation units)" ON)
set(CMAKE_UNITY_BUILD ${SPARSEVIEW_UNITY})
# Sources per unity translation unit: 24 puts every target in one (the largest, server/http, has
# 18 files), so each parses its headers and generates CLI11's inline code once.
set(CMAKE_UNITY_BUILD_BATCH_SIZE 24)
set(SPARSEVIEW_DEBUG_INFO "-g1" CACHE STRING "Debug-info flag of RelWithDebInfo builds (-g for full)")
add_compile_options($<$<CONFIG:RelWithDebInfo>:${SPARSEVIEW_DEBUG_INFO}>)
# The test and corpus-replay programs' own code (assertions, fixtures' set-up) is not where their
# time goes: the libraries they test keep the build type's optimization, the programs get -Og,
# which compiles about a quarter faster than -O2 (code generation is most of a test file's cost).
set(SPARSEVIEW_TEST_OPT "-Og" CACHE STRING
    "Optimization flag of the test and fuzz-replay programs' own sources in optimized builds")

# lld links in a third of the time of GNU ld (the test programs link OpenCV, CGAL's GMP/MPFR,
# Boost and FFmpeg); used whenever the compiler accepts it (lld-14 from install-deps.sh).
option(SPARSEVIEW_LLD "Link with lld when the compiler accepts -fuse-ld=lld" ON)
if(SPARSEVIEW_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX -fuse-ld=lld SPARSEVIEW_HAVE_LLD)
  if(SPARSEVIEW_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

option(SPARSEVIEW_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(SPARSEVIEW_BUILD_TESTS "Build the tests" ON)
option(SPARSEVIEW_BUILD_BENCHMARKS "Build the benchmarks" ON)
set(SPARSEVIEW_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory with real evaluation data (merton_college/); tests skip what is absent")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/sparseview.cmake)
include(cmake/sanitize.cmake)  # SPARSEVIEW_SANITIZE, SPARSEVIEW_FUZZ (issue 19)

add_subdirectory(core)
add_subdirectory(server)
if(SPARSEVIEW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SPARSEVIEW_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
# Fuzz targets (issue 19): libFuzzer executables with SPARSEVIEW_FUZZ, else corpus replay tests
# (ctest -L fuzz).
if(SPARSEVIEW_BUILD_TESTS OR SPARSEVIEW_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()
