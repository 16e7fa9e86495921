#include "server/http/serve.h"

#include <malloc.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <iostream>

#include "core/util/error.h"
#include "server/http/jobs.h"
#include "server/http/log.h"
#include "server/http/scene_store.h"
#include "server/http/work_queue.h"

namespace sv::server {

std::filesystem::path DefaultDataDir() {
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg && *xdg && std::filesystem::path(xdg).is_absolute())
    return std::filesystem::path(xdg) / "sparseview";
  const char* home = std::getenv("HOME");
  if (home && *home) return std::filesystem::path(home) / ".local" / "share" / "sparseview";
  throw InputError("no --data directory given, and neither XDG_DATA_HOME nor HOME is set", "data");
}

std::string DefaultReplicaName() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0 && host[0]) return host;
  return "sparseview";
}

void BoundAllocatorRetention() {
  // glibc serves an allocation above the mmap threshold with its own mapping, returned to the
  // kernel on free. The threshold is dynamic by default: freeing a large mapped block raises it to
  // that block's size (up to 32 MiB), after which the images, textures (llvmpipe keeps them in
  // malloc'ed memory) and buffers of every scene load come from the heaps of the thread that
  // allocated them, and an evicted scene's memory stays in those heaps, fragmented between live
  // blocks. Measured (bench/serve_memory.sh: 12 scenes of 10 views at 768x576, budget 100 MB):
  // peak RSS 539 MB with the default, 278 MB with this fixed 128 KiB threshold (1 MiB: 363 MB).
  // Setting it also turns the dynamic adjustment off.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
}

int RunServe(const ServeOptions& options) {
  BoundAllocatorRetention();
  std::signal(SIGPIPE, SIG_IGN);  // A peer closing early must not kill the process.
  Logger log(2);
  const std::filesystem::path data = options.data_dir.empty() ? DefaultDataDir() : options.data_dir;

  Engine engine(options.engine);
  SceneStoreOptions so;
  so.data_dir = data;
  so.max_memory_bytes = options.max_scene_memory_mb << 20;
  so.load.max_image_pixels = options.max_image_pixels;
  so.tar.max_member_bytes = options.service.upload_limit;
  so.tar.max_total_bytes = options.service.upload_limit;
  so.demo_on_first_start = options.demo;
  so.write_demo = &Engine::WriteDemoScene;
  const std::string replica =
      options.replica_name.empty() ? DefaultReplicaName() : options.replica_name;
  so.replica = replica;
  so.sync_interval_s = options.sync_interval_s;
  SceneStore store(
      so, [&engine](Scene s) { return engine.Prepare(std::move(s)); }, log);
  store.Open();

  WorkQueue upload_queue("upload", 1, options.upload_queue);
  WorkQueue render_queue("render", options.render_workers, options.render_queue,
                         [&engine] { return engine.CreateWorkerState(); });
  Metrics metrics;
  ServiceOptions service_options = options.service;
  service_options.replica = replica;
  Service service(service_options, store, engine, render_queue, upload_queue, metrics, log);
  // Photo imports (PUT of plain photos): jobs persisted under <data>/jobs (shared by the
  // replicas; each runs its own), one import at a time.
  JobStore jobs(data / "jobs", store, log);
  jobs.Open();
  WorkQueue import_queue("import", 1, options.upload_queue);
  PhotoImportJobs imports(jobs, store, import_queue, log);
  service.SetPhotoImports(&imports);
  HttpServer server(options.http, service, store, log);
  const std::uint16_t port = server.Listen();

  // Loading runs on the upload worker, so uploads queue behind it and /healthz answers meanwhile.
  upload_queue.TrySubmit([&store, &log](WorkerState*) {
    try {
      store.LoadAll();
      store.StartSync();  // Other replicas' changes to a shared data directory.
      const StoreStats st = store.Stats();
      log.Info("scenes loaded", {{"scenes", st.scenes}, {"memory_bytes", st.memory_bytes}});
    } catch (const std::exception& e) {
      log.Error("loading the scene store failed", {{"error", e.what()}});
    }
  });

  const std::string host = options.http.host.find(':') != std::string::npos
                               ? "[" + options.http.host + "]"
                               : options.http.host;
  const std::string url = "http://" + host + ":" + std::to_string(port) + "/";
  log.Info("listening",
           {{"url", url},
            {"data", data.string()},
            {"replica", replica},
            {"io_threads", options.http.threads},
            {"render_workers", options.render_workers},
            {"render_queue", options.render_queue},
            {"auth", options.service.token.empty() ? "open" : "bearer token for PUT and DELETE"},
            {"cors_origins", options.service.cors_origins},
            {"engine", engine.Readiness()}});
  if (options.service.token.empty() && options.http.host != "127.0.0.1" &&
      options.http.host != "localhost" && options.http.host != "::1")
    log.Warn("listening beyond loopback without a token: anyone who reaches it can change scenes");
  std::cout << "sparseview: serving " << url << " (data " << data.string() << ")\n"
            << "  open it in a browser for the viewer, or try: curl " << url << "v1/scenes"
            << std::endl;

  const int cut = server.Run();
  render_queue.Shutdown();  // Before the server's io_context goes: jobs post their replies to it.
  upload_queue.Shutdown();
  import_queue.Shutdown();  // A running import finishes (it is marked failed if killed instead).
  log.Info("stopped", {{"connections_cut", cut}});
  return 0;
}

}  // namespace sv::server
