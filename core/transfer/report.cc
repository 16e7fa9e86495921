#include "core/transfer/report.h"

#include <Eigen/Dense>
#include <chrono>

namespace sv {
namespace {

nlohmann::json Vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
nlohmann::json Mat(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    j.push_back(nlohmann::json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return j;
}

}  // namespace

nlohmann::json TransferReportToJson(const TransferResult& r) {
  nlohmann::json j;
  j["format"] = kTransferReportFormat;
  j["version"] = kTransferReportVersion;
  j["method"] = TransferMethodName(r.method);
  j["width"] = r.width;
  j["height"] = r.height;
  j["views_used"] = r.views;
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : r.points) {
    nlohmann::json o;
    o["id"] = p.id;
    if (p.valid) {
      o["x"] = p.x.x();
      o["y"] = p.x.y();
      o["sigma"] = p.sigma;
    } else {
      o["x"] = nullptr;
      o["y"] = nullptr;
      o["sigma"] = nullptr;
      o["reason"] = p.reason;
    }
    o["estimates"] = p.estimates_kept;
    o["seed"] = p.seed;
    nlohmann::json c = nlohmann::json::array();
    for (const auto& e : p.candidates)
      if (e.kept) c.push_back(nlohmann::json::array({e.x.x(), e.x.y()}));
    o["candidates"] = std::move(c);
    pts.push_back(std::move(o));
  }
  j["points"] = std::move(pts);
  // Every point left without a position, with its reason (also in "points").
  nlohmann::json left_out = nlohmann::json::array();
  for (const auto& p : r.points)
    if (!p.valid) left_out.push_back({{"id", p.id}, {"seed", p.seed}, {"reason", p.reason}});
  j["left_out"] = std::move(left_out);
  nlohmann::json basis = nlohmann::json::array();
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& p : r.pairs) {
    for (const auto& b : p.bases)
      basis.push_back({{"views", {p.view_a, p.view_b}},
                       {"ids", {b.ids[0], b.ids[1], b.ids[2], b.ids[3]}},
                       {"score_px", b.score_px},
                       {"sigma_px", {b.sigma_px[0], b.sigma_px[1]}}});
    nlohmann::json o = {{"views", {p.view_a, p.view_b}},
                        {"model", p.model},
                        {"seeds", p.seeds},
                        {"rms_px", p.rms_px},
                        {"rejected_seeds", p.rejected_seeds}};
    if (p.model == "paper-basis") o["bases_tested"] = p.bases_tested;
    if (p.model == "reconstruction") o["iterations"] = p.iterations;
    pairs.push_back(std::move(o));
  }
  j["basis"] = std::move(basis);
  nlohmann::json sources = nlohmann::json::array();
  for (const auto& s : r.sources)
    sources.push_back({{"view", s.view},
                       {"seeds", s.shared_seeds},
                       {"F_novel_from_src", Mat(s.F_novel_from_src)},
                       {"epipole_in_src", Vec(s.epipole_in_src)},
                       {"epipole_in_novel", Vec(s.epipole_in_novel)},
                       {"rms_epipolar_px", s.rms_epipolar_px}});
  j["sources"] = std::move(sources);
  j["pairs"] = std::move(pairs);
  j["warnings"] = r.warnings;
  nlohmann::json t = nlohmann::json::object();
  for (const auto& [k, v] : r.timing_ms)
    t[k] = v;
  j["timing_ms"] = std::move(t);
  return j;
}

nlohmann::json RunTransferRequest(const Scene& scene, const SceneGeometry& geometry,
                                  const nlohmann::json& body, TransferOptions options,
                                  const std::string& source) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const SeedsDocument doc = ParseSeedsDocument(body, source);
  if (doc.method) options.method = ParseTransferMethod(*doc.method);
  if (doc.sources) options.sources = *doc.sources;
  const auto t1 = Clock::now();
  TransferResult r = Transfer(scene, geometry, doc, options);
  const auto t2 = Clock::now();
  nlohmann::json j = TransferReportToJson(r);
  const auto t3 = Clock::now();
  const auto ms = [](auto a, auto b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  j["timing_ms"]["parse"] = ms(t0, t1);
  j["timing_ms"]["report"] = ms(t2, t3);
  j["timing_ms"]["total"] = ms(t0, t3);
  return j;
}

}  // namespace sv
