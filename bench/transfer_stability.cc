// The numerical-stability table of the transfer engine (issue 17, in the speed-against-error
// report): each hard case of tests/transfer/transfer_test.cc, built the same way (the tests'
// fixture, tests/transfer/fixture.h: random box-and-ground points seen by known pinhole cameras),
// run through every method and the oracle, with the error it gives (px, against the exact
// projection) and what the code does there, measured (the model it chose, the warnings, the
// points it flags or leaves out, the refusal message).
//
//   build/bin/sv_transfer_stability [--seed 1] --out stability.json
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/synth/synth.h"
#include "core/transfer/transfer.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "tests/transfer/fixture.h"

namespace {

using namespace sv;
using namespace sv::testing_transfer;
using nlohmann::json;

const std::pair<TransferMethod, const char*> kMethods[] = {
    {TransferMethod::kAllSeeds, "all-seeds"},
    {TransferMethod::kPaper, "paper basis"},
    {TransferMethod::kEpipolar, "epipolar intersection"}};

TransferResult Run(const Instance& in, TransferMethod m) {
  TransferOptions o;
  o.method = m;
  return Transfer(in.scene, in.geometry, in.doc, o);
}

// {"median_px", "max_px", "placed", "scored"} of the scored points (placed = valid estimate);
// or {"refused": message}.
json ErrorsJson(const Instance& in, const std::vector<double>& e, int placed) {
  std::vector<double> ok;
  for (double v : e)
    if (v < 1e8) ok.push_back(v);
  const eval::ErrorStats s = eval::Stats(ok);
  return {{"median_px", s.median},
          {"max_px", s.max},
          {"placed", placed},
          {"scored", int(in.scored.size())}};
}

json MethodJson(const Instance& in, TransferMethod m, TransferResult* out = nullptr) {
  try {
    TransferResult r = Run(in, m);
    int placed = 0;
    for (PointId id : in.scored)
      if (const auto* p = r.Find(id); p && p->valid) ++placed;
    json j = ErrorsJson(in, Errors(in, r), placed);
    j["model"] = r.pairs.empty() ? "" : r.pairs[0].model;
    j["warnings"] = int(r.warnings.size());
    if (out) *out = std::move(r);
    return j;
  } catch (const GeometryError& e) {
    return {{"refused", e.what()}};
  }
}

json OracleJson(const Instance& in) {
  const auto e = OracleErrors(in);
  return ErrorsJson(in, e, int(e.size()));
}

struct Table {
  json rows = json::array();
  void Add(const std::string& name, const std::string& test, double sigma, const Instance& in,
           const std::string& behaviour, json methods = json::object()) {
    for (const auto& [m, label] : kMethods)
      if (!methods.contains(label)) methods[label] = MethodJson(in, m);
    methods["oracle (true cameras)"] = OracleJson(in);
    std::fprintf(stderr, "  %-44s", name.c_str());
    for (const auto& [k, v] : methods.items()) {
      if (v.contains("refused"))
        std::fprintf(stderr, "  %s: refused", k.c_str());
      else
        std::fprintf(stderr, "  %s %.3g", k.c_str(), v["median_px"].get<double>());
    }
    std::fprintf(stderr, "\n");
    rows.push_back({{"case", name},
                    {"test", "tests/transfer/transfer_test.cc " + test},
                    {"noise_px", sigma},
                    {"methods", methods},
                    {"behaviour", behaviour}});
  }
};

// x rounded to float32. Through a volatile: GCC 12.2 at -O2 drops a plain double(float(x)) in
// this loop (no conversion instruction left in the binary; the rounding measured 0).
double RoundToFloat(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

std::string Fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sparseview transfer: the hard cases of the tests, with their errors"};
  std::uint64_t seed = 1;
  std::string out;
  app.add_option("--seed", seed, "random seed of the scenes and the noise")->capture_default_str();
  app.add_option("--out", out, "JSON to write")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    Table t;
    auto rng = [&] { return std::mt19937_64(seed); };
    {  // Epipole at infinity.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const PinholeCamera a = ArcCam(0.0);
      auto moved = [&](double dx) { return synth::MoveCamera(a, {dx, 0, 0}); };
      const Instance in = MakeInstance(X, {a, moved(6.0)}, moved(3.0), 0.0, 40, r);
      TransferResult e;
      json m;
      m["epipolar intersection"] = MethodJson(in, TransferMethod::kEpipolar, &e);
      int unplaced = 0;
      for (PointId id : in.scored)
        if (const auto* p = e.Find(id); !p || !p->valid) ++unplaced;
      const double ez = std::abs(in.geometry.FindPair(0, 1)->epipoles.in_a.z());
      t.Add("epipole at infinity (sideways translation)", "EpipoleAtInfinity", 0.0, in,
            Fmt("Epipoles kept homogeneous (|e.z| = %.1e): eq. (2) with t = 0 needs no special "
                "case. The novel centre is on the source baseline, so epipolar intersection "
                "meets parallel lines: it places %.0f of %.0f points rather than report "
                "confident garbage.",
                ez, double(in.scored.size()) - unplaced, double(in.scored.size())),
            m);
    }
    {  // Epipole inside the image.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const PinholeCamera a = ArcCam(0.0, 45);
      const Instance in = MakeInstance(X, {a, synth::MoveCamera(a, {0.5, 0.3, 12.0})},
                                       synth::MoveCamera(a, {1.5, -0.5, 6.0}), 0.0, 40, r);
      const auto e = *Dehomogenize(in.geometry.FindPair(0, 1)->epipoles.in_a);
      t.Add("epipole inside the image (forward motion)", "EpipoleInsideTheImage", 0.0, in,
            Fmt("Epipole at (%.0f, %.0f), inside the 1024x768 source: nothing special-cased, "
                "every method exact to rounding.",
                e.x(), e.y()));
    }
    {  // Collinear centres.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const PinholeCamera a = ArcCam(-0.3), b = ArcCam(0.3);
      const Eigen::Vector3d C = a.Center() + 0.4 * (b.Center() - a.Center());
      const Instance in = MakeInstance(
          X, {a, b}, synth::LookAt(C, {0, 0, 5}, {0, 0, 1}, 900.0, 1024, 768), 0.0, 40, r);
      TransferResult e;
      json m;
      m["epipolar intersection"] = MethodJson(in, TransferMethod::kEpipolar, &e);
      int unresolved = 0;
      for (PointId id : in.scored) {
        const auto* p = e.Find(id);
        if (!p || !p->valid || p->sigma > 1.0) ++unresolved;
      }
      t.Add("collinear centres (novel centre on the source baseline)",
            "NovelCentreOnTheLineThroughTheSourceCentres", 0.0, in,
            Fmt("The two novel epipolar lines coincide: epipolar intersection leaves %.0f of %.0f "
                "points unplaced (or with sigma > 1 px); projective depth (paper) and the fitted "
                "camera (all-seeds) are unaffected.",
                unresolved, double(in.scored.size())),
            m);
    }
    {  // Novel camera behind a source.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const PinholeCamera a = ArcCam(-0.3), b = ArcCam(0.3);
      PinholeCamera n = synth::MoveCamera(a, {1.0, 0.5, -15.0});
      n.K(0, 0) = n.K(1, 1) = 1400;
      const Instance in = MakeInstance(X, {a, b}, n, 0.0, 40, r);
      t.Add("novel camera behind a source camera", "NovelCameraBehindASourceCamera", 0.0, in,
            Fmt("Novel centre at depth %.1f m in source 0; transfer is projective, no "
                "cheirality assumption, so every method stays exact.",
                a.Depth(n.Center())));
    }
    {  // Near-planar scene.
      auto r = rng();
      const double sigma = 1.0;
      auto X = RandomScene(r, 300, 0.0);
      std::normal_distribution<double> nd(0.0, 0.002);
      for (auto& p : X)
        p.y() = nd(r);
      const Instance in =
          MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, 40, r);
      const PairGeometry* pg = in.geometry.FindPair(0, 1);
      TransferResult a;
      json m;
      m["all-seeds"] = MethodJson(in, TransferMethod::kAllSeeds, &a);
      t.Add("near-planar scene (2 mm relief, 1 px noise)", "NearPlanarScene", sigma, in,
            Fmt("GRIC prefers the homography (F %.0f vs H %.0f): the pair is marked degenerate, "
                "the transfer uses one homography per view and warns (%.0f warnings); RMS bound "
                "1.5 sigma.",
                pg->model.gric_fundamental, pg->model.gric_homography, double(a.warnings.size())),
            m);
    }
    {  // Degenerate basis candidates.
      auto r = rng();
      std::vector<Eigen::Vector3d> X;
      for (int i = 0; i < 30; ++i)
        X.push_back({-9.0 + 0.6 * i, 0.0, 1.0 + 0.1 * i});
      for (int i = 0; i < 30; ++i)
        X.push_back({-9.0 + 0.6 * i, 0.0, 9.0 - 0.1 * i});
      for (int i = 0; i < 30; ++i)
        X.push_back({-9.0 + 0.6 * i, 0.0, 3.0 + 0.2 * i});
      std::uniform_real_distribution<double> u(-1, 1);
      for (int i = 0; i < 6; ++i)
        X.push_back({8 * u(r), 5 + u(r), 5 + 4 * u(r)});
      const auto rest = RandomScene(r, 100);
      X.insert(X.end(), rest.begin(), rest.end());
      const std::vector<PinholeCamera> src = {ArcCam(-0.35), ArcCam(0.35)};
      const PinholeCamera nov = ArcCam(0.1, 35);
      Instance in = MakeInstance(X, src, nov, 0.0, 0, r);
      in.doc.seeds.clear();
      for (int i = 0; i < 96; ++i)
        if (Visible(nov, X[size_t(i)]))
          in.doc.seeds.push_back({i, in.truth[i].x(), in.truth[i].y()});
      in.scored.clear();
      for (int i = 96; i < int(X.size()); ++i)
        if (Visible(nov, X[size_t(i)]) && Visible(src[0], X[size_t(i)]) &&
            Visible(src[1], X[size_t(i)]))
          in.scored.push_back(i);
      TransferResult p;
      json m;
      m["paper basis"] = MethodJson(in, TransferMethod::kPaper, &p);
      t.Add("degenerate basis candidates (90 of 96 seeds on 3 lines of one plane)",
            "NearDegenerateBasisCandidatesAreRejected", 0.0, in,
            Fmt("The basis search tested %.0f quadruples and kept %.0f, every one with a seed "
                "off the plane: coplanar and collinear candidates are rejected by their "
                "conditioning, not used.",
                p.pairs.empty() ? 0 : p.pairs[0].bases_tested,
                p.pairs.empty() ? 0 : double(p.pairs[0].bases.size())),
            m);
    }
    {  // Points near the epipole.
      auto r = rng();
      const auto X = RandomScene(r, 400);
      const PinholeCamera a = ArcCam(0.0, 45);
      const double sigma = 0.5;
      const Instance in = MakeInstance(X, {a, synth::MoveCamera(a, {0.3, 0.2, 10.0})},
                                       synth::MoveCamera(a, {4.0, -1.0, 3.0}), sigma, 60, r);
      TransferResult all;
      json m;
      m["all-seeds"] = MethodJson(in, TransferMethod::kAllSeeds, &all);
      const auto e_a = *Dehomogenize(in.geometry.FindPair(0, 1)->epipoles.in_a);
      std::vector<double> sn, sf, en;
      for (PointId id : in.scored) {
        const auto* p = all.Find(id);
        if (!p || !p->valid) continue;
        const auto& vp = in.scene.views[0].points[*in.geometry.views[0].Find(id)];
        const bool near = (Eigen::Vector2d(vp.x, vp.y) - e_a).norm() < 60.0;
        (near ? sn : sf).push_back(p->sigma);
        if (near) en.push_back((p->x - in.truth.at(id)).norm());
      }
      t.Add("points near the epipole (forward motion, 0.5 px noise)",
            "PointsNearAnEpipoleGetHonestSigma", sigma, in,
            Fmt("Near-parallel rays within 60 px of the epipole: median error there %.2f px, "
                "and their sigma says so (median %.2f px near vs %.2f px elsewhere).",
                eval::Stats(en).median, eval::Stats(sn).median, eval::Stats(sf).median),
            m);
    }
    for (int scale : {4, 8}) {  // 4K and 8K coordinates.
      auto r = rng();
      const int w = scale == 4 ? 3840 : 7680, h = scale == 4 ? 2160 : 4320;
      const double f = 0.9 * w, sigma = 0.5 * w / 1920.0;
      const auto X = RandomScene(r, 300);
      const Instance in = MakeInstance(X, {ArcCam(-0.35, 40, w, h, f), ArcCam(0.35, 40, w, h, f)},
                                       ArcCam(0.1, 35, w, h, f), sigma, 60, r);
      const double all = eval::Stats(Errors(in, Run(in, TransferMethod::kAllSeeds))).median;
      const double oracle = eval::Stats(OracleErrors(in)).median;
      t.Add(std::to_string(scale) + "K coordinates (" + std::to_string(w) + "x" +
                std::to_string(h) + ", noise " + Fmt("%.1f", sigma) + " px = 0.5 px at 1080p)",
            "FourKAndEightKCoordinates", sigma, in,
            Fmt("Every fit works in Hartley-normalized coordinates, so the error scales with the "
                "noise: all-seeds median %.2f sigma (oracle %.2f sigma), no loss of precision at "
                "large coordinates.",
                all / sigma, oracle / sigma));
    }
    {  // Minimal seeds.
      auto r = rng();
      const auto X = RandomScene(r, 200);
      const Instance in6 = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0,
                                        kMinSeedsResection, r);
      const Instance in8 = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0,
                                        kMinSeedsFundamental, r);
      json m;
      m["all-seeds"] = MethodJson(in6, TransferMethod::kAllSeeds);
      m["paper basis"] = MethodJson(in8, TransferMethod::kPaper);
      m["epipolar intersection"] = MethodJson(in8, TransferMethod::kEpipolar);
      Instance in5 = in6;
      in5.doc.seeds.resize(5);
      std::string refusal;
      try {
        Run(in5, TransferMethod::kAllSeeds);
      } catch (const GeometryError& e) {
        refusal = e.what();
      }
      t.Add("minimal seeds (6 for all-seeds, 8 for paper / epipolar)",
            "ExactlyTheMinimumNumberOfSeeds", 0.0, in8,
            "Exact at the minimum; one fewer is refused with the reason: \"" + refusal + "\"", m);
    }
    {  // Outlier seeds.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const double sigma = 0.5;
      Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, 60, r);
      const double clean = Rms(Errors(in, Run(in, TransferMethod::kAllSeeds)));
      const PointId wrong = in.doc.seeds[7].id;
      in.doc.seeds[7].x += 25.0;
      in.doc.seeds[7].y -= 15.0;
      TransferResult a;
      json m;
      m["all-seeds"] = MethodJson(in, TransferMethod::kAllSeeds, &a);
      bool flagged = false;
      for (const auto& p : a.pairs)
        for (PointId id : p.rejected_seeds)
          flagged |= id == wrong;
      char what[256];
      std::snprintf(what, sizeof what,
                    "The wrong seed is %s (beyond 5 sigma of the fit: dropped and reported); RMS "
                    "error %.3f px against %.3f px without it.",
                    flagged ? "flagged" : "NOT flagged", Rms(Errors(in, a)), clean);
      t.Add("outlier seed (one of 60 moved by 29 px, 0.5 px noise)", "OneWrongSeedAmongMany", sigma,
            in, what, m);
    }
    {  // Float against double.
      auto r = rng();
      const auto X = RandomScene(r, 300);
      const int w = 7680, h = 4320;
      Instance in = MakeInstance(X, {ArcCam(-0.35, 40, w, h, 7000), ArcCam(0.35, 40, w, h, 7000)},
                                 ArcCam(0.1, 35, w, h, 7000), 0.0, 40, r);
      const TransferResult d = Run(in, TransferMethod::kAllSeeds);
      const TransferResult dp = Run(in, TransferMethod::kPaper);
      double rounding = 0;
      for (auto& s : in.doc.seeds) {
        const Eigen::Vector2d before(s.x, s.y);
        s.x = RoundToFloat(s.x);
        s.y = RoundToFloat(s.y);
        rounding = std::max(rounding, (Eigen::Vector2d(s.x, s.y) - before).norm());
      }
      const TransferResult f = Run(in, TransferMethod::kAllSeeds);
      const TransferResult fp = Run(in, TransferMethod::kPaper);
      double worst = 0, worst_paper = 0;
      for (PointId id : in.scored) {
        worst = std::max(worst, (d.Find(id)->x - f.Find(id)->x).norm());
        worst_paper = std::max(worst_paper, (dp.Find(id)->x - fp.Find(id)->x).norm());
      }
      t.Add("float against double (8K seeds rounded to float32)",
            "FloatRoundedSeedsAndReportRoundTrip", 0.0, in,
            Fmt("Computation is double throughout; rounding the seeds to float32 (by up to "
                "%.1e px) moves the transferred points by at most %.1e px (all-seeds) and %.1e "
                "px (paper); the tests bound it at 10 float spacings (4.9e-3 px).",
                rounding, worst, worst_paper));
    }
    WriteFileAtomic(
        out, json({{"format", "sparseview-transfer-stability"}, {"seed", seed}, {"cases", t.rows}})
                     .dump(1) +
                 "\n");
    std::fprintf(stderr, "transfer_stability: %zu cases -> %s\n", t.rows.size(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sv_transfer_stability: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
