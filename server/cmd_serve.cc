// `sparseview serve`: the HTTP render service (server/http/, issue 6). Every limit is an option
// with its default shown by --help; server/README.md documents them.
#include <cstdlib>
#include <thread>

#include "core/util/error.h"
#include "server/commands.h"
#include "server/http/serve.h"

namespace sv::cli {

void AddServeCommand(CLI::App& app) {
  auto opts = std::make_shared<server::ServeOptions>();
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  opts->http.threads = cores;
  opts->render_workers = cores;
  auto data = std::make_shared<std::string>();
  auto token = std::make_shared<std::string>();
  auto gl = std::make_shared<std::string>();
  auto upload_limit = std::make_shared<std::size_t>(server::kDefaultUploadLimit);
  auto body_limit = std::make_shared<std::size_t>(server::kDefaultJsonBodyLimit);
  auto max_mp = std::make_shared<double>(100.0);
  auto no_demo = std::make_shared<bool>(false);

  CLI::App* cmd = app.add_subcommand(
      "serve", "Run the HTTP render service (API v1, proto/openapi.yaml) until SIGTERM/SIGINT");
  cmd->add_option("--data", *data,
                  "Data directory holding the scene store (default: $XDG_DATA_HOME/sparseview, "
                  "else ~/.local/share/sparseview)");
  cmd->add_option("--host", opts->http.host, "Address to listen on")->capture_default_str();
  cmd->add_option("--port", opts->http.port, "TCP port (0: any free port, printed at start)")
      ->capture_default_str();
  CLI::Option* token_opt = cmd->add_option(
      "--token", *token,
      "Bearer token required for PUT and DELETE (default: $SPARSEVIEW_TOKEN; unset: "
      "open)");
  cmd->add_option("--threads", opts->http.threads, "I/O threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--render-workers", opts->render_workers,
                  "Render workers, each with its own GL context")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--render-queue", opts->render_queue,
                  "Renders/transfers that may wait for a worker; beyond it: 503 + Retry-After")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--upload-queue", opts->upload_queue,
                  "Uploads that may wait for the upload worker; beyond it: 503 + Retry-After")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--max-scene-memory", opts->max_scene_memory_mb,
                  "Memory budget (MB) for loaded scenes; least recently used ones are evicted "
                  "beyond it and reloaded when needed")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--gl", *gl, "GL backend: auto|egl|osmesa (default: $SPARSEVIEW_GL, else auto)")
      ->check(CLI::IsMember({"auto", "egl", "osmesa"}));
  cmd->add_option("--upload-limit", *upload_limit, "Largest PUT body (a scene tar), e.g. 256MiB")
      ->transform(CLI::AsSizeValue(false))
      ->default_str("256MiB");
  cmd->add_option("--body-limit", *body_limit, "Largest transfer/render request body, e.g. 1MiB")
      ->transform(CLI::AsSizeValue(false))
      ->default_str("1MiB");
  cmd->add_option("--render-cache", opts->service.render_cache_bytes,
                  "Memory for encoded render answers kept for repeated requests, e.g. 64MiB "
                  "(0: none; ETags and 304 still work)")
      ->transform(CLI::AsSizeValue(false))
      ->default_str("64MiB");
  cmd->add_option("--header-limit", opts->http.header_limit, "Largest request header (bytes)")
      ->capture_default_str()
      ->check(CLI::Range(1024, 1 << 20));
  cmd->add_option("--read-timeout", opts->http.read_timeout_s,
                  "Seconds a read may wait for the next byte (also the keep-alive idle time)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--request-timeout", opts->http.request_timeout_s,
                  "Seconds to receive a whole request (header and body)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  cmd->add_option("--upload-timeout", opts->http.upload_timeout_s,
                  "Seconds to receive a whole PUT upload")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 86400.0));
  cmd->add_option("--drain-timeout", opts->http.drain_timeout_s,
                  "Seconds in-flight requests get to finish after SIGTERM/SIGINT")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_option("--cors-origin", opts->service.cors_origins,
                  "Browser origin allowed by CORS (repeatable; \"*\" for any). Default: CORS off");
  cmd->add_option("--max-image-megapixels", *max_mp,
                  "Refuse scene images above this many megapixels, before decoding them")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 10000.0));
  cmd->add_flag("--no-demo", *no_demo, "Do not create the demo scene in a new data directory");
  cmd->add_option("--movie-limit", opts->service.movie.max_megapixels,
                  "Refuse movies (POST /movie) above this many megapixels, frames x width x height "
                  "(413)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--movie-max-frames", opts->service.movie.max_frames,
                  "Refuse movies with more frames (413)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--replica-name", opts->replica_name,
                  "Name of this replica in the X-Sparseview-Replica header and the logs "
                  "(default: $SPARSEVIEW_REPLICA, else the host name)");
  cmd->add_option("--sync-interval", opts->sync_interval_s,
                  "Seconds between looks for other replicas' changes to a shared --data "
                  "directory (inotify answers sooner where the file system has it)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 60.0));

  cmd->callback([opts, data, token, token_opt, gl, upload_limit, body_limit, max_mp, no_demo] {
    server::ServeOptions o = *opts;
    o.data_dir = *data;
    if (token_opt->count() == 0) {
      const char* env = std::getenv("SPARSEVIEW_TOKEN");
      o.service.token = env ? env : "";
    } else {
      if (token->empty())
        throw InputError("--token is empty (omit it to leave the API open)", "token");
      o.service.token = *token;
    }
    std::string backend = *gl;
    if (backend.empty()) {
      const char* env = std::getenv("SPARSEVIEW_GL");
      backend = env && *env ? env : "auto";
    }
    if (backend != "auto" && backend != "egl" && backend != "osmesa")
      throw InputError("SPARSEVIEW_GL=\"" + backend + "\" (accepted: auto, egl, osmesa)", "gl");
    o.engine.gl = backend;
    o.service.upload_limit = *upload_limit;
    o.service.json_body_limit = *body_limit;
    o.max_image_pixels = static_cast<long long>(*max_mp * 1e6);
    o.demo = !*no_demo;
    if (o.replica_name.empty()) {
      const char* env = std::getenv("SPARSEVIEW_REPLICA");
      o.replica_name = env ? env : "";
    }
    server::RunServe(o);
  });
}

}  // namespace sv::cli
