# Tests of the HTTP service (server/): shared support for the in-process and the real-process cases.
add_library(sv_server_testing STATIC server_testing.cc process_testing.cc)
target_include_directories(sv_server_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sv_server_testing PUBLIC sv_scene nlohmann_json::nlohmann_json opencv_core
                      PRIVATE sv_warnings)
target_compile_definitions(sv_server_testing PRIVATE SV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     SV_DEFAULT_BIN="$<TARGET_FILE:sparseview>")

# The handlers, the store, jobs and the tar reader without sockets; the real `sparseview serve`
# process over TCP; the view-specification routes (POST seeds and movie, render with "view") on
# the demo scene.
sv_add_test(server_test
  SOURCES tar_reader_test.cc scene_store_test.cc service_test.cc openapi_test.cc jobs_test.cc
          render_cache_test.cc server_process_test.cc view_routes_test.cc
  DEPS sv_http sv_server_testing sv_movie sv_synth opencv_imgcodecs
  TIMEOUT 300)

# The browser viewer in headless Chromium against the real server, driven by playwright-core
# (tests/js/viewer_test.mjs; deploy/install-deps.sh installs chromium and the npm packages); the
# path's MP4 is decoded with FFmpeg (sv_movie). Run alone: one of them measures the frame rate
# of a drag (>= 15 fps), which other tests on the same two cores would take from it.
sv_add_test(server_viewer_browser_test
  SOURCES viewer_browser_test.cc
  DEPS sv_server_testing sv_movie
  TIMEOUT 180
  RUN_SERIAL)

