# The sparseview executable: command line (import, synth, info, ...) and the HTTP server.
# Each subcommand lives in its own cmd_<name>.cc and is registered in cli.cc.
file(GLOB SV_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM SV_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_subdirectory(viewer)  # sv_viewer: the browser viewer page, embedded at build time.
add_subdirectory(http)  # sv_http: the HTTP service behind `sparseview serve`.
sv_add_library(sv_server
  SOURCES ${SV_SERVER_SOURCES}
  DEPS sv_scene sv_synth sv_vgg sv_transfer sv_matching sv_pipeline sv_eval sv_http CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(sv_server PUBLIC sv_photos sv_colmap)  # import photos / colmap, seeds --photo

add_executable(sparseview main.cc)
target_link_libraries(sparseview PRIVATE sv_server sv_warnings)
# View specifications and movies (`sparseview seeds|render --view-spec`, `sparseview movie`).
target_link_libraries(sv_server PUBLIC sv_views sv_movie)
# Only the shared libraries the binary calls become its runtime dependencies: sv_codec's private
# OpenCV imgcodecs (the benchmark's and tests' comparison encoders, never called here) does not,
# and neither do the packages it drags in (README "Deploy", the runtime image's closure).
target_link_options(sparseview PRIVATE -Wl,--as-needed)
