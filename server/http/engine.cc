// Glue between the service and the engine (core/pipeline), the one file of server/http that names
// the engine modules: the GL share group is created once (Engine()), every render worker gets its
// own context and Renderer on its thread (CreateWorkerState), a scene's precomputation and its
// textures are built once when it is loaded (Prepare), and every request runs the same pipeline
// as `sparseview render` (Transfer, Render).
#include "server/http/engine.h"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <set>

#include "core/codec/codec.h"
#include "core/movie/movie.h"
#include "core/pipeline/novel_view.h"
#include "core/pipeline/render_novel_view.h"
#include "core/render/gl_context.h"
#include "core/render/renderer.h"
#include "core/render/scene_textures.h"
#include "core/synth/synth.h"
#include "core/transfer/transfer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/timing.h"
#include "core/views/view_seeds.h"
#include "server/http/render_cache.h"

namespace sv::server {

struct EngineSceneState {
  ScenePrecomputation pre;
  std::shared_ptr<const render::SceneTextures> textures;  // null without GL
  // Self-calibrations by set of views (view specifications that need metric cameras); the one
  // of every view is computed at load, for the scene summary.
  std::shared_ptr<views::CalibrationCache> calibrations;
};

struct Engine::Impl {
  std::shared_ptr<render::GlShareGroup> group;  // null when no GL context could be created
  std::string gl_error;                         // why, when group is null
  // A 4x4 texture for each worker's warm-up render (shader compilation and the driver's first-use
  // costs, about 100 ms on llvmpipe, are paid at start, not by the first client).
  std::shared_ptr<const render::SceneTextures> warmup_texture;
};

namespace {

class RenderWorker : public WorkerState {
 public:
  std::unique_ptr<render::GlContext> context;
  std::unique_ptr<render::Renderer> renderer;
  std::string error;  // Why this worker cannot render (context creation failed).
};

std::size_t CpuBytes(const Scene& scene) {
  std::size_t bytes = sizeof(Scene);
  for (const SceneView& v : scene.views) {
    bytes += v.pixels.total() * v.pixels.elemSize();
    bytes += v.points.size() * sizeof(ViewPoint) + v.edges.size() * sizeof(ViewEdge);
    bytes += v.image.size() + sizeof(SceneView);
  }
  return bytes;
}

// The fields a transfer body may have: the seeds document's, and "report" (what POST /seeds
// answers beside the document, ignored) so that its answer can be posted as it is.
const std::set<std::string>& TransferFields() {
  static const std::set<std::string> f = {"width",  "height", "seeds",   "sources",
                                          "method", "report", "withhold"};
  return f;
}
const std::set<std::string>& RenderOptionFields() {
  static const std::set<std::string> f = {"format", "quality", "overlay", "background",
                                          "interactive"};
  return f;
}

// The seeds document of a request body: the body itself, or the seeds a view request ("view")
// turns into. Unknown fields are refused (InputError naming the field).
nlohmann::json SeedsDocumentOf(const LoadedScene& scene, const nlohmann::json& body,
                               const std::set<std::string>& extra, nlohmann::json* report) {
  if (body.is_object() && body.contains("view")) {
    if (body.contains("seeds"))
      throw InputError("request body: give \"seeds\" or \"view\", not both", "view");
    const views::ViewRequest request =
        views::ParseViewRequest(body, "request body", int(scene.scene.views.size()), extra);
    const views::ViewContext ctx{scene.scene, scene.engine->pre.geometry,
                                 *scene.engine->calibrations};
    views::ViewSeeds seeds = views::SeedsForView(ctx, request);
    if (report) *report = std::move(seeds.report);
    return std::move(seeds.document);
  }
  std::set<std::string> allowed = TransferFields();
  allowed.insert(extra.begin(), extra.end());
  views::RejectUnknownFields(body, "", allowed, "request body");
  return body;
}

std::size_t PrecomputationBytes(const ScenePrecomputation& pre) {
  std::size_t bytes = sizeof(ScenePrecomputation);
  for (const auto& v : pre.geometry.views)
    bytes += sizeof(ViewFrame) + v.index.size() * (sizeof(PointId) + sizeof(int) + 16);
  for (const PairGeometry* p : pre.geometry.FittedPairs())
    bytes += sizeof(PairGeometry) + p->points.size() * sizeof(PairPoint) +
             p->X.size() * sizeof(Eigen::Vector4d) +
             p->X_covariance.size() * sizeof(Eigen::Matrix4d);
  bytes += pre.meshes->Bytes();
  if (pre.subsets) bytes += pre.subsets->Bytes();
  return bytes;
}

}  // namespace

Engine::Engine(EngineOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  render::GlContextOptions gl;
  gl.backend = render::ParseGlBackend(options_.gl, "--gl");
  try {
    impl_->group = render::GlShareGroup::Create(gl);
    impl_->warmup_texture = render::SceneTextures::Upload(
        impl_->group, std::vector<cv::Mat>{cv::Mat(4, 4, CV_8UC3, cv::Scalar(128, 128, 128))});
  } catch (const std::exception& e) {
    impl_->group.reset();
    impl_->gl_error = e.what();
  }
}

Engine::~Engine() = default;

bool Engine::RenderAvailable() const {
  return impl_->group != nullptr;
}

std::string Engine::RendererIdentity() const {
  static const std::string build = ExecutableBuildId();
  if (!impl_->group) return build + "|no GL";
  const auto& info = impl_->group->info();
  return build + "|" + info.platform + "|" + info.renderer + "|" + info.version;
}

nlohmann::json Engine::Readiness() const {
  if (!impl_->group)
    return {{"ok", false},
            {"gl", options_.gl},
            {"detail", "no OpenGL context (renders answer 503): " + impl_->gl_error}};
  const auto& info = impl_->group->info();
  return {{"ok", true},
          {"gl", info.platform},
          {"gl_renderer", info.renderer},
          {"gl_version", info.version},
          {"software", info.software},
          {"detail", "GL context on " + info.platform + " (" + info.renderer + ")"}};
}

std::unique_ptr<WorkerState> Engine::CreateWorkerState() const {
  auto w = std::make_unique<RenderWorker>();
  if (!impl_->group) {
    w->error = impl_->gl_error;
    return w;
  }
  try {
    w->context = impl_->group->CreateContext();
    w->renderer = std::make_unique<render::Renderer>(*w->context);
    // A full-size two-source plan: program compilation, the multisample framebuffers at the
    // common output size and the composition passes all get their first use here.
    RenderPlan plan;
    plan.width = 768;
    plan.height = 576;
    for (int k = 0; k < 2; ++k) {
      SourcePlan source;
      source.view = 0;
      PlanTriangle t;
      t.dst = {Eigen::Vector2d(0, 0), Eigen::Vector2d(767, 0), Eigen::Vector2d(0, 575)};
      t.src = {Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 0), Eigen::Vector2d(0, 3)};
      t.src_from_dst = Eigen::Vector3d(3.0 / 767, 3.0 / 575, 1.0).asDiagonal();
      source.triangles.push_back(t);
      plan.sources.push_back(source);
    }
    (void)w->renderer->Render(plan, *impl_->warmup_texture);
  } catch (const std::exception& e) {
    w->renderer.reset();
    w->context.reset();
    w->error = e.what();
  }
  return w;
}

std::shared_ptr<const LoadedScene> Engine::Prepare(Scene scene) const {
  auto loaded = std::make_shared<LoadedScene>();
  auto state = std::make_shared<EngineSceneState>();
  // Meshes for every pair of views and every view's mesh with all views (PrecomputePairMeshes),
  // so that no two-view request pays a tessellation; other sets of views, and every set beyond
  // the eager limits, are built for the requests that use them, on first use, and cached.
  const int n = int(scene.views.size());
  const bool eager = PrecomputeWhole(scene);
  PrecomputeOptions precompute;
  precompute.all_view_meshes = eager;
  precompute.geometry.eager = eager;
  state->pre = PrecomputeScene(scene, precompute);
  auto t0 = SteadyClock::now();
  if (eager) PrecomputePairMeshes(scene, state->pre);
  const double pair_mesh_ms = MsSince(t0);
  t0 = SteadyClock::now();
  // A large scene's textures are uploaded by the first render that uses each view.
  if (impl_->group)
    state->textures = eager ? render::SceneTextures::Upload(impl_->group, scene)
                            : render::SceneTextures::OnFirstUse(impl_->group, scene);
  const double textures_ms = MsSince(t0);
  t0 = SteadyClock::now();
  state->calibrations = std::make_shared<views::CalibrationCache>();
  // The self-calibration (a metric bundle adjustment over every view) is what only camera, orbit
  // and rectified views need, and the largest part of a large scene's load (measured at PUT: 0.4
  // of 0.9 s at 10 views, 1.1 of 2.8 s at 20, 12 of 21 s at 50): beyond the eager limits the
  // first such request computes it (cached), and the summary says so.
  if (eager) {
    loaded->engine_summary["self_calibration"] =
        views::SelfCalibrationToJson(*state->calibrations->Get(scene, state->pre.geometry, {}));
  } else {
    loaded->engine_summary["self_calibration"] = {
        {"ok", nullptr},
        {"deferred", true},
        {"detail", "computed on the first camera, orbit or rectified view request (a scene of " +
                       std::to_string(n) + " views; up to " + std::to_string(kWholeSceneViews) +
                       " views and " + std::to_string(kWholeSceneObservations) +
                       " point observations it is computed at load)"}};
  }
  const double calibration_ms = MsSince(t0);

  loaded->memory.cpu_bytes = CpuBytes(scene) + PrecomputationBytes(state->pre);
  loaded->memory.gpu_bytes = state->textures ? state->textures->gl_bytes() : 0;
  nlohmann::json pairs = nlohmann::json::array();
  // A lazy geometry (a scene past the eager limits) has fitted no pair yet: the summary lists
  // only what the scene's metadata says of its pairs.
  for (const PairGeometry* pp : state->pre.geometry.FittedPairs()) {
    const PairGeometry& p = *pp;
    double max_px = 0.0;
    for (const PairPoint& q : p.points)
      if (q.inlier) max_px = std::max(max_px, q.residual.Max());
    pairs.push_back({{"views", {p.view_a, p.view_b}},
                     {"has_fundamental", p.has_fundamental},
                     {"inliers", p.num_inliers},
                     {"rms_epipolar_px", p.rms_epipolar_px},
                     {"max_epipolar_px", max_px},
                     {"sigma_px", p.sigma_px},
                     {"degenerate", p.degenerate}});
  }
  t0 = SteadyClock::now();
  nlohmann::json triangles = precompute.all_view_meshes ? nlohmann::json::array() : nullptr;
  std::vector<int> all(scene.views.size());
  for (size_t v = 0; v < all.size(); ++v)
    all[v] = int(v);
  for (int v = 0; precompute.all_view_meshes && v < n; ++v) {
    const auto& t = state->pre.meshes->Get(scene, state->pre.geometry, v, all)->tess;
    triangles.push_back({{"view", t.view},
                         {"triangles", t.counts.triangles},
                         {"degenerate_dropped", t.counts.degenerate_dropped},
                         {"excluded", t.counts.excluded},
                         {"crossings", t.counts.crossings}});
  }
  loaded->engine_summary["pairs"] = std::move(pairs);
  loaded->engine_summary["triangles"] = std::move(triangles);
  loaded->engine_summary["render"] = state->textures != nullptr;
  loaded->engine_summary["precompute_ms"] = {
      {"geometry", state->pre.geometry_ms}, {"meshes", state->pre.mesh_ms},
      {"pair_meshes", pair_mesh_ms},        {"textures", textures_ms},
      {"self_calibration", calibration_ms}, {"all_view_meshes", MsSince(t0)}};
  loaded->scene = std::move(scene);
  loaded->engine = std::move(state);
  return loaded;
}

MemoryEstimate Engine::Measure(const LoadedScene& scene) const {
  MemoryEstimate m;
  m.cpu_bytes = CpuBytes(scene.scene) + (scene.engine ? PrecomputationBytes(scene.engine->pre) : 0);
  m.gpu_bytes = scene.engine && scene.engine->textures ? scene.engine->textures->gl_bytes() : 0;
  return m;
}

nlohmann::json Engine::Transfer(const LoadedScene& scene, const nlohmann::json& seeds) const {
  if (!scene.engine) throw EngineUnavailable("the scene was not prepared by the engine");
  return RunTransferRequest(scene.scene, scene.engine->pre.geometry,
                            SeedsDocumentOf(scene, seeds, {}, nullptr));
}

nlohmann::json Engine::Seeds(const LoadedScene& scene, const nlohmann::json& body) const {
  if (!scene.engine) throw EngineUnavailable("the scene was not prepared by the engine");
  const views::ViewRequest request =
      views::ParseViewRequest(body, "request body", int(scene.scene.views.size()));
  const views::ViewContext ctx{scene.scene, scene.engine->pre.geometry,
                               *scene.engine->calibrations};
  views::ViewSeeds seeds = views::SeedsForView(ctx, request);
  nlohmann::json out = std::move(seeds.document);
  out["report"] = std::move(seeds.report);
  return out;
}

void Engine::CheckMovie(const Scene& meta, const nlohmann::json& body,
                        const MovieLimitOptions& limits) {
  const movie::MovieRequest request =
      movie::ParseMovieRequest(body, "request body", int(meta.views.size()));
  const auto [W, H] = views::PathSize(meta, request.path);
  try {
    movie::CheckMovieLimits(request, W, H, {limits.max_megapixels, limits.max_frames});
  } catch (const movie::MovieTooLarge& e) {
    throw RequestTooLarge(e.what(), e.field());
  }
}

MovieOutput Engine::Movie(WorkerState& worker, const LoadedScene& scene, const nlohmann::json& body,
                          const MovieLimitOptions& limits) const {
  auto& w = static_cast<RenderWorker&>(worker);
  if (!w.renderer) throw EngineUnavailable("no OpenGL context on this render worker: " + w.error);
  if (!scene.engine || !scene.engine->textures)
    throw EngineUnavailable("the scene's textures are not on the GPU (no GL context at load)");
  const movie::MovieRequest request =
      movie::ParseMovieRequest(body, "request body", int(scene.scene.views.size()));
  // The muxer writes a file (faststart rewrites it); it lives only for this request.
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("sparseview-movie-" + std::to_string(reinterpret_cast<std::uintptr_t>(&w)) + "-" +
       std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  struct Remove {
    std::filesystem::path p;
    ~Remove() {
      std::error_code ec;
      std::filesystem::remove_all(p, ec);
    }
  } remove{dir};
  movie::MovieResult r;
  try {
    r = movie::RenderMovie(scene.scene, scene.engine->pre, *scene.engine->calibrations, *w.renderer,
                           *scene.engine->textures, request,
                           {limits.max_megapixels, limits.max_frames}, dir / "movie.mp4");
  } catch (const movie::MovieTooLarge& e) {
    throw RequestTooLarge(e.what(), e.field());
  }
  MovieOutput out;
  out.bytes = ReadFile(dir / "movie.mp4");
  out.frames = r.frames;
  out.width = r.width;
  out.height = r.height;
  out.fps = r.fps;
  out.sources = r.sources;
  out.timing_ms = r.timing_ms;
  return out;
}

RenderOutput Engine::Render(WorkerState& worker, const LoadedScene& scene,
                            const nlohmann::json& seeds, const RenderOptions& options) const {
  auto& w = static_cast<RenderWorker&>(worker);
  if (!w.renderer) throw EngineUnavailable("no OpenGL context on this render worker: " + w.error);
  if (!scene.engine || !scene.engine->textures)
    throw EngineUnavailable("the scene's textures are not on the GPU (no GL context at load)");
  const NovelViewPlan plan = PlanNovelView(
      scene.scene, scene.engine->pre, SeedsDocumentOf(scene, seeds, RenderOptionFields(), nullptr));
  NovelViewOutputOptions out;
  out.encode.format =
      options.format == "jpeg" ? codec::ImageFormat::kJpeg : codec::ImageFormat::kPng;
  if (options.interactive) UseInteractiveSettings(&out);
  out.encode.jpeg_quality =
      options.quality != 0
          ? options.quality
          : (options.interactive ? kInteractiveJpegQuality : codec::kDefaultJpegQuality);
  out.encode.background = {std::uint8_t(options.background[0]), std::uint8_t(options.background[1]),
                           std::uint8_t(options.background[2])};
  std::string overlay;
  for (const std::string& o : options.overlay)
    overlay += (overlay.empty() ? "" : ",") + o;
  out.overlay = render::ParseOverlaySet(overlay);
  RenderedNovelView image = RenderNovelView(*w.renderer, *scene.engine->textures, plan, out);
  RenderOutput result;
  result.bytes.assign(reinterpret_cast<const char*>(image.bytes.data()), image.bytes.size());
  result.content_type = codec::MimeType(out.encode.format);
  result.timing_ms = plan.timing_ms;
  result.timing_ms.insert(result.timing_ms.end(), image.timing_ms.begin(), image.timing_ms.end());
  const nlohmann::json counts = TriangleCountsToJson(plan.plan.counts);
  for (auto it = counts.begin(); it != counts.end(); ++it)
    result.triangles.push_back({it.key(), it.value().get<int>()});
  for (const SourcePlan& s : plan.plan.sources)
    result.sources.push_back(s.view);
  return result;
}

bool Engine::WriteDemoScene(const std::filesystem::path& dir) {
  synth::SynthOptions options;
  options.preset = synth::Preset::kHouseOccluded;
  options.mark_tjunctions = true;
  synth::WriteSynthScene(synth::Synthesize(options), dir);
  return true;
}

}  // namespace sv::server
