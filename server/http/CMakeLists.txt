# The HTTP render service (issue 6): scene store, tar reader, engine glue, work queues, handlers and
# the Boost.Beast server. A library of its own so that tests call the handlers without sockets.
find_package(Boost 1.74 REQUIRED)
sv_add_library(sv_http
  SOURCES message.cc log.cc metrics.cc tar_reader.cc work_queue.cc engine.cc scene_store.cc
          service.cc http_server.cc serve.cc handler_support.cc view_handlers.cc
          jobs.cc service_jobs.cc service_seeds.cc service_scenes.cc service_render.cc render_cache.cc
  DEPS sv_scene sv_util nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS Boost::headers)
# The engine (core/pipeline) is called from engine.cc only.
target_link_libraries(sv_http PRIVATE sv_pipeline sv_synth sv_views sv_movie)
# Photo imports (jobs) and seeds from a photo (issue 15).
target_link_libraries(sv_http PUBLIC sv_photos)
# SHA-256 of the render answers' entity tags (render_cache.cc).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(sv_http PRIVATE OpenSSL::Crypto)
# The browser viewer page GET / serves (server/viewer, embedded at build time).
target_link_libraries(sv_http PRIVATE sv_viewer)
