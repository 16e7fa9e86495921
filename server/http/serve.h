// `sparseview serve`: wires the scene store, the engine, the work queues, the handlers and the HTTP
// server together, runs until SIGTERM/SIGINT and drains. Options and their defaults are documented
// in server/README.md and `sparseview serve --help`.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "server/http/engine.h"
#include "server/http/http_server.h"
#include "server/http/service.h"

namespace sv::server {

struct ServeOptions {
  std::filesystem::path data_dir;  // Empty: DefaultDataDir().
  HttpServerOptions http;
  ServiceOptions service;
  EngineOptions engine;
  int render_workers = 2;
  std::size_t render_queue = 32;  // Jobs that may wait for a render worker.
  std::size_t upload_queue = 4;   // Uploads that may wait for the (single) upload worker.
  std::size_t max_scene_memory_mb = 2048;
  long long max_image_pixels = 100'000'000;
  bool demo = true;  // Create the demo scene on first start.
  // Names this replica (X-Sparseview-Replica, logs); empty: the host name.
  std::string replica_name;
  double sync_interval_s = 0.5;  // How often to look for other replicas' changes to the store.
};

// The host name (a pod's name on Kubernetes, the container id under Docker), else "sparseview".
std::string DefaultReplicaName();

// $XDG_DATA_HOME/sparseview, else $HOME/.local/share/sparseview. Throws InputError when neither
// variable is set.
std::filesystem::path DefaultDataDir();

// Runs the server; prints "sparseview: serving http://HOST:PORT/ ..." on stdout once it listens.
// Returns the process exit code (0 after a clean drain). Throws std::runtime_error when it cannot
// start (data directory locked, address in use).
int RunServe(const ServeOptions& options);

}  // namespace sv::server
