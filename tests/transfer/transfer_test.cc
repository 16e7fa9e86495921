// Transfer engine against ground truth: exactness without noise, noise bounds derived from sigma
// relative to the oracle (true cameras), and every hard case of issue 3 as its own test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <thread>

#include "core/synth/synth.h"
#include "core/transfer/report.h"
#include "core/util/error.h"
#include "tests/testing/testing.h"
#include "tests/transfer/fixture.h"

namespace sv {
namespace {

using namespace testing_transfer;

constexpr double kExactPx = 1e-6;
const TransferMethod kAll[] = {TransferMethod::kAllSeeds, TransferMethod::kPaper,
                               TransferMethod::kEpipolar};

TransferResult RunMethod(const Instance& in, TransferMethod m, std::vector<int> sources = {}) {
  TransferOptions opt;
  opt.method = m;
  opt.sources = std::move(sources);
  return Transfer(in.scene, in.geometry, in.doc, opt);
}

void ExpectExact(const Instance& in, TransferMethod m, double tol = kExactPx) {
  const TransferResult r = RunMethod(in, m);
  ASSERT_FALSE(in.scored.empty());
  EXPECT_LT(MaxError(in, r), tol) << TransferMethodName(m);
}

TEST(Transfer, SigmaZeroIsExactForEveryMethod) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 40, rng);
  for (TransferMethod m : kAll)
    ExpectExact(in, m);
}

// Noise bounds. For the all-seeds method (maximum likelihood) the error of a transferred point is
// the oracle's (triangulation noise, identical) plus that of the estimated novel camera: 11
// parameters from 2S seed coordinates give an average extra variance of about (11 / 2S) sigma^2
// per coordinate at the seeds, times a leverage factor <= 2 away from them (extrapolation), i.e.
// RMS^2 <= oracle_RMS^2 + 2 * 2 * (11 / 2S) sigma^2; 20% on top for the sampling spread of an RMS
// over ~100 points. The paper's method carries the noise of its four basis points into every
// transfer; its sigma (held-out seeds) must be honest: RMS(error / sigma) within [0.3, 3].
TEST(Transfer, NoiseBoundsRelativeToTheOracle) {
  for (double sigma : {0.1, 0.5, 1.0, 2.0}) {
    auto rng = sv::testing::TestRng();
    SCOPED_TRACE(::testing::Message() << "seed " << sv::testing::TestSeed() << " sigma " << sigma);
    const auto X = RandomScene(rng, 300);
    const int S = 60;
    const Instance in =
        MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, S, rng);
    const double oracle = Rms(OracleErrors(in));
    const TransferResult all = RunMethod(in, TransferMethod::kAllSeeds);
    const double bound =
        1.2 * std::sqrt(oracle * oracle + 2.0 * 2.0 * 11.0 / (2.0 * S) * sigma * sigma);
    EXPECT_LT(Rms(Errors(in, all)), bound) << "oracle RMS " << oracle;
    EXPECT_GT(Rms(Errors(in, all)), 0.8 * oracle);  // nothing beats the true cameras by much
    const TransferResult paper = RunMethod(in, TransferMethod::kPaper);
    std::vector<double> z;
    for (PointId id : in.scored) {
      const auto* p = paper.Find(id);
      ASSERT_TRUE(p && p->valid);
      z.push_back((p->x - in.truth.at(id)).norm() / (std::sqrt(2.0) * p->sigma));
    }
    EXPECT_GT(Rms(z), 0.3);
    EXPECT_LT(Rms(z), 3.0);
    // And all-seeds' sigma is honest too.
    z.clear();
    for (PointId id : in.scored) {
      const auto* p = all.Find(id);
      z.push_back((p->x - in.truth.at(id)).norm() / (std::sqrt(2.0) * p->sigma));
    }
    EXPECT_GT(Rms(z), 0.5);
    EXPECT_LT(Rms(z), 2.0);
  }
}

TEST(Transfer, EpipoleAtInfinity) {
  // Sideways translation between the sources and to the novel view: parallel image planes, every
  // epipole at infinity (t = 0 in eq. (2)).
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const PinholeCamera a = ArcCam(0.0);
  auto moved = [&](double dx) { return synth::MoveCamera(a, {dx, 0, 0}); };
  const Instance in = MakeInstance(X, {a, moved(6.0)}, moved(3.0), 0.0, 40, rng);
  const PairGeometry* pg = in.geometry.FindPair(0, 1);
  ASSERT_TRUE(pg && pg->has_fundamental);
  EXPECT_LT(std::abs(pg->epipoles.in_a.z()), 1e-9);
  for (TransferMethod m : {TransferMethod::kAllSeeds, TransferMethod::kPaper})
    ExpectExact(in, m);
  const TransferResult r = RunMethod(in, TransferMethod::kPaper);
  EXPECT_LT(std::abs(r.Source(0)->epipole_in_novel.z()), 1e-6);
  // The epipolar baseline has parallel epipolar lines here (the novel centre is on the source
  // baseline); it must not report confident garbage.
  const TransferResult e = RunMethod(in, TransferMethod::kEpipolar);
  for (PointId id : in.scored) {
    const auto* p = e.Find(id);
    if (p && p->valid) {
      EXPECT_LT((p->x - in.truth.at(id)).norm(), 4.0 * std::sqrt(2.0) * p->sigma + 1e-6);
    }
  }
}

TEST(Transfer, EpipoleInsideTheImage) {
  // Forward motion: the epipoles are near the image centres.
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const PinholeCamera a = ArcCam(0.0, 45);
  const PinholeCamera b = synth::MoveCamera(a, {0.5, 0.3, 12.0});
  const PinholeCamera n = synth::MoveCamera(a, {1.5, -0.5, 6.0});
  const Instance in = MakeInstance(X, {a, b}, n, 0.0, 40, rng);
  const PairGeometry* pg = in.geometry.FindPair(0, 1);
  ASSERT_TRUE(pg && pg->has_fundamental);
  const auto e = Dehomogenize(pg->epipoles.in_a);
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->x() > 0 && e->x() < 1023 && e->y() > 0 && e->y() < 767) << e->transpose();
  for (TransferMethod m : kAll)
    ExpectExact(in, m);
}

TEST(Transfer, NovelCentreOnTheLineThroughTheSourceCentres) {
  // Epipolar-line intersection breaks down (both novel epipolar lines coincide); projective depth
  // and the all-seeds camera do not.
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const PinholeCamera a = ArcCam(-0.3), b = ArcCam(0.3);
  const Eigen::Vector3d C = a.Center() + 0.4 * (b.Center() - a.Center());
  const PinholeCamera n = synth::LookAt(C, {0, 0, 5}, {0, 0, 1}, 900.0, 1024, 768);
  const Instance in = MakeInstance(X, {a, b}, n, 0.0, 40, rng);
  ExpectExact(in, TransferMethod::kAllSeeds);
  ExpectExact(in, TransferMethod::kPaper);
  const TransferResult e = RunMethod(in, TransferMethod::kEpipolar);
  int unresolved = 0;
  for (PointId id : in.scored) {
    const auto* p = e.Find(id);
    if (!p || !p->valid || p->sigma > 1.0) ++unresolved;
  }
  EXPECT_GT(unresolved, static_cast<int>(in.scored.size()) / 2)
      << "epipolar intersection should flag the degeneracy";
}

TEST(Transfer, NovelCameraBehindASourceCamera) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const PinholeCamera a = ArcCam(-0.3), b = ArcCam(0.3);
  PinholeCamera n = synth::MoveCamera(a, {1.0, 0.5, -15.0});  // 15 m behind camera a
  n.K(0, 0) = n.K(1, 1) = 1400;                               // zoomed in to see the scene
  const Instance in = MakeInstance(X, {a, b}, n, 0.0, 40, rng);
  ASSERT_LT(a.Depth(n.Center()), 0.0);
  for (TransferMethod m : kAll)
    ExpectExact(in, m);
}

TEST(Transfer, NearPlanarScene) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  // 3% relief: still a fundamental-matrix scene without noise.
  {
    const auto X = RandomScene(rng, 300, 0.03);
    const Instance in =
        MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 40, rng);
    ASSERT_FALSE(in.geometry.FindPair(0, 1)->degenerate);
    ExpectExact(in, TransferMethod::kAllSeeds);
  }
  // Relief below the noise: the pair is degenerate and a homography is the whole model; the error
  // is bounded by the parallax the model ignores plus the noise.
  {
    const double sigma = 1.0;
    auto X = RandomScene(rng, 300, 0.0);
    std::normal_distribution<double> n(0.0, 0.002);
    for (auto& p : X)
      p.y() = n(rng);  // 2 mm off the plane y = 0
    const Instance in =
        MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, 40, rng);
    const PairGeometry* pg = in.geometry.FindPair(0, 1);
    ASSERT_TRUE(pg->degenerate) << "GRIC F " << pg->model.gric_fundamental << " H "
                                << pg->model.gric_homography;
    const TransferResult r = RunMethod(in, TransferMethod::kAllSeeds);
    ASSERT_EQ(r.pairs.size(), 1u);
    EXPECT_EQ(r.pairs[0].model, "homography");
    EXPECT_FALSE(r.warnings.empty());
    // Each homography estimate has error ~ sigma (source point) + sigma * sqrt(8/S) (fit): fused
    // over the two views, RMS below 1.5 sigma.
    EXPECT_LT(Rms(Errors(in, r)), 1.5 * sigma);
  }
}

TEST(Transfer, PlanarSceneIsOneHomographyAndExactWithoutNoise) {
  auto rng = sv::testing::TestRng();
  auto X = RandomScene(rng, 200, 0.0);
  for (auto& p : X)
    p.y() = 0.0;
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 20, rng);
  EXPECT_TRUE(in.geometry.FindPair(0, 1)->degenerate);
  for (TransferMethod m : kAll) {
    const TransferResult r = RunMethod(in, m);
    EXPECT_EQ(r.pairs[0].model, "homography");
    EXPECT_LT(MaxError(in, r), kExactPx);
  }
}

TEST(Transfer, NearDegenerateBasisCandidatesAreRejected) {
  // Most seeds on one plane and on two lines; only a few off it: the basis search must skip the
  // coplanar and collinear quadruples (lowest residual first) and still find a valid basis.
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  std::vector<Eigen::Vector3d> X;
  // Three oblique lines on the plane y = 0 (oblique so that they are not epipolar lines too).
  for (int i = 0; i < 30; ++i)
    X.push_back({-9.0 + 0.6 * i, 0.0, 1.0 + 0.1 * i});
  for (int i = 0; i < 30; ++i)
    X.push_back({-9.0 + 0.6 * i, 0.0, 9.0 - 0.1 * i});
  for (int i = 0; i < 30; ++i)
    X.push_back({-9.0 + 0.6 * i, 0.0, 3.0 + 0.2 * i});
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 6; ++i)
    X.push_back({8 * u(rng), 5 + u(rng), 5 + 4 * u(rng)});  // off the plane
  const auto rest = RandomScene(rng, 100);
  X.insert(X.end(), rest.begin(), rest.end());
  const std::vector<PinholeCamera> src = {ArcCam(-0.35), ArcCam(0.35)};
  const PinholeCamera nov = ArcCam(0.1, 35);
  Instance in = MakeInstance(X, src, nov, 0.0, 0, rng);
  // Seeds: the 90 plane points and the 6 off-plane ones.
  in.doc.seeds.clear();
  for (int i = 0; i < 96; ++i)
    if (Visible(nov, X[i])) in.doc.seeds.push_back({i, in.truth[i].x(), in.truth[i].y()});
  in.scored.clear();
  for (int i = 96; i < static_cast<int>(X.size()); ++i)
    if (Visible(nov, X[i]) && Visible(src[0], X[i]) && Visible(src[1], X[i]))
      in.scored.push_back(i);
  const TransferResult r = RunMethod(in, TransferMethod::kPaper);
  ASSERT_FALSE(r.pairs[0].bases.empty());
  EXPECT_GT(r.pairs[0].bases_tested,
            static_cast<int>(r.pairs[0].bases.size()));  // some were rejected
  for (const auto& b : r.pairs[0].bases) {
    int off = 0;
    for (PointId id : b.ids)
      off += id >= 90;
    EXPECT_GE(off, 1) << "a basis of coplanar seeds was accepted";
  }
  EXPECT_LT(MaxError(in, r), kExactPx);
}

TEST(Transfer, PointsNearAnEpipoleGetHonestSigma) {
  // Forward motion with the FOE inside the image: points near it are triangulated from nearly
  // parallel rays; their error is large but their sigma says so.
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 400);
  const PinholeCamera a = ArcCam(0.0, 45);
  const PinholeCamera b = synth::MoveCamera(a, {0.3, 0.2, 10.0});
  const PinholeCamera n = synth::MoveCamera(a, {4.0, -1.0, 3.0});
  const double sigma = 0.5;
  const Instance in = MakeInstance(X, {a, b}, n, sigma, 60, rng);
  const TransferResult r = RunMethod(in, TransferMethod::kAllSeeds);
  const auto e_a = *Dehomogenize(in.geometry.FindPair(0, 1)->epipoles.in_a);
  int near = 0, within = 0;
  std::vector<double> sig_near, sig_far;
  for (PointId id : in.scored) {
    const auto* p = r.Find(id);
    ASSERT_TRUE(p && p->valid);
    const auto& vp = in.scene.views[0].points[*in.geometry.views[0].Find(id)];
    const bool is_near = (Eigen::Vector2d(vp.x, vp.y) - e_a).norm() < 60.0;
    (is_near ? sig_near : sig_far).push_back(p->sigma);
    const double z = (p->x - in.truth.at(id)).norm() / (std::sqrt(2.0) * p->sigma);
    if (is_near) {
      ++near;
      within += z < 3.5;
    }
  }
  ASSERT_GE(near, 3);
  EXPECT_GE(within, near - 1);  // chi(2) beyond 3.5 has probability 0.2%
  std::sort(sig_near.begin(), sig_near.end());
  std::sort(sig_far.begin(), sig_far.end());
  EXPECT_GT(sig_near[sig_near.size() / 2], 2.0 * sig_far[sig_far.size() / 2]);
}

TEST(Transfer, FourKAndEightKCoordinates) {
  for (int scale : {4, 8}) {
    auto rng = sv::testing::TestRng();
    SCOPED_TRACE(::testing::Message() << sv::testing::TestSeed() << " " << scale << "K");
    const int w = scale == 4 ? 3840 : 7680, h = scale == 4 ? 2160 : 4320;
    const double f = 0.9 * w;
    const auto X = RandomScene(rng, 300);
    const Instance in = MakeInstance(X, {ArcCam(-0.35, 40, w, h, f), ArcCam(0.35, 40, w, h, f)},
                                     ArcCam(0.1, 35, w, h, f), 0.0, 40, rng);
    for (TransferMethod m : kAll)
      ExpectExact(in, m);
    // Noise scaled with the resolution keeps the error scaled too (normalization makes the
    // estimators scale-invariant): compare against 1080p-equivalent sigma of 0.5 px.
    const double sigma = 0.5 * w / 1920.0;
    auto rng2 = sv::testing::TestRng();
    const Instance noisy = MakeInstance(X, {ArcCam(-0.35, 40, w, h, f), ArcCam(0.35, 40, w, h, f)},
                                        ArcCam(0.1, 35, w, h, f), sigma, 60, rng2);
    const double oracle = Rms(OracleErrors(noisy));
    EXPECT_LT(Rms(Errors(noisy, RunMethod(noisy, TransferMethod::kAllSeeds))),
              1.2 * std::sqrt(oracle * oracle + 2.0 * 2.0 * 11.0 / 120.0 * sigma * sigma));
  }
}

TEST(Transfer, ExactlyTheMinimumNumberOfSeeds) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 200);
  Instance in6 =
      MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, kMinSeedsResection, rng);
  ExpectExact(in6, TransferMethod::kAllSeeds);
  Instance in8 = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0,
                              kMinSeedsFundamental, rng);
  ExpectExact(in8, TransferMethod::kPaper);
  ExpectExact(in8, TransferMethod::kEpipolar);
}

TEST(Transfer, OneWrongSeedAmongMany) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const double sigma = 0.5;
  Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, 60, rng);
  const double clean = Rms(Errors(in, RunMethod(in, TransferMethod::kAllSeeds)));
  const PointId wrong = in.doc.seeds[7].id;
  in.doc.seeds[7].x += 25.0;  // a mis-click
  in.doc.seeds[7].y -= 15.0;
  for (TransferMethod m : {TransferMethod::kAllSeeds, TransferMethod::kPaper}) {
    const TransferResult r = RunMethod(in, m);
    bool flagged = false;
    for (const auto& p : r.pairs)
      for (PointId id : p.rejected_seeds)
        flagged |= id == wrong;
    for (const auto& w : r.warnings)
      flagged |= w.find(std::to_string(wrong)) != std::string::npos;
    EXPECT_TRUE(flagged) << TransferMethodName(m);
    if (m == TransferMethod::kAllSeeds) {
      EXPECT_LT(Rms(Errors(in, r)), 1.1 * clean);
    }
  }
}

// Every point consistent with the pair geometry within its noise gets a position; only the gross
// outliers injected into one source view are refused, each with its reason in the report.
TEST(Transfer, OnlyInjectedOutliersAreLeftWithoutAPosition) {
  for (double sigma : {0.0, 0.5, 1.0}) {
    auto rng = sv::testing::TestRng();
    SCOPED_TRACE(::testing::Message() << "seed " << sv::testing::TestSeed() << " sigma " << sigma);
    const auto X = RandomScene(rng, 400);
    Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), sigma, 60, rng);
    // Move 12 points of source view 1 off their epipolar lines by 12-30 px (mismatches):
    // across the line, whose direction is that to the epipole (the image of view 0's centre).
    std::set<PointId> seeds, outliers;
    for (const Seed& s : in.doc.seeds)
      seeds.insert(s.id);
    const Eigen::Vector3d e = in.sources[1].P() * in.sources[0].Center().homogeneous();
    std::uniform_real_distribution<double> len(12.0, 30.0);
    std::bernoulli_distribution side(0.5);
    for (ViewPoint& p : in.scene.views[1].points) {
      if (outliers.size() >= 12) break;
      if (seeds.count(p.id) || !in.scene.views[0].FindPoint(p.id)) continue;
      const Eigen::Vector2d along = (e.head<2>() - e.z() * Eigen::Vector2d(p.x, p.y)).normalized();
      const Eigen::Vector2d across(-along.y(), along.x());
      const Eigen::Vector2d moved =
          Eigen::Vector2d(p.x, p.y) + (side(rng) ? 1.0 : -1.0) * len(rng) * across;
      p.x = moved.x();
      p.y = moved.y();
      outliers.insert(p.id);
    }
    in.geometry = ComputeSceneGeometry(in.scene);
    const TransferResult r = RunMethod(in, TransferMethod::kAllSeeds);
    const nlohmann::json report = TransferReportToJson(r);
    std::set<PointId> left_out;
    for (const auto& j : report["left_out"]) {
      left_out.insert(j["id"].get<PointId>());
      EXPECT_NE(j["reason"].get<std::string>().find("outlier of views 0-1"), std::string::npos)
          << j.dump();
    }
    for (PointId id : outliers) {
      const TransferredPoint* p = r.Find(id);
      ASSERT_NE(p, nullptr);
      EXPECT_FALSE(p->valid) << "outlier " << id << " placed";
    }
    EXPECT_EQ(left_out.size(), outliers.size());
    for (const TransferredPoint& p : r.points) {
      if (outliers.count(p.id)) continue;
      EXPECT_TRUE(p.valid) << "point " << p.id << " (seed " << p.seed << "): " << p.reason;
      EXPECT_FALSE(left_out.count(p.id)) << p.id;
    }
  }
}

TEST(Transfer, FloatRoundedSeedsAndReportRoundTrip) {
  // sparseview computes in double throughout; seeds that come from float32 sources (a viewer, a
  // GPU) move the result by no more than their rounding amplified by the fit, and the report's
  // numbers round-trip exactly through JSON.
  auto rng = sv::testing::TestRng();
  const auto X = RandomScene(rng, 300);
  const int w = 7680, h = 4320;
  Instance in = MakeInstance(X, {ArcCam(-0.35, 40, w, h, 7000), ArcCam(0.35, 40, w, h, 7000)},
                             ArcCam(0.1, 35, w, h, 7000), 0.0, 40, rng);
  const TransferResult d = RunMethod(in, TransferMethod::kAllSeeds);
  for (auto& s : in.doc.seeds) {
    s.x = static_cast<float>(s.x);
    s.y = static_cast<float>(s.y);
  }
  const TransferResult f = RunMethod(in, TransferMethod::kAllSeeds);
  const double ulp = 7680.0 * 6e-8;  // float spacing near 7680 px: 2^-11 = 4.9e-4 px
  for (PointId id : in.scored)
    EXPECT_LT((d.Find(id)->x - f.Find(id)->x).norm(), 10 * ulp);
  const nlohmann::json j = nlohmann::json::parse(TransferReportToJson(d).dump());
  for (const auto& p : j["points"]) {
    const auto* tp = d.Find(p["id"].get<PointId>());
    EXPECT_EQ(p["x"].get<double>(), tp->x.x());
    EXPECT_EQ(p["y"].get<double>(), tp->x.y());
  }
}

TEST(Transfer, ThreeSourcesFuseCandidatesIntoAPolygon) {
  auto rng = sv::testing::TestRng();
  SCOPED_TRACE(sv::testing::TestSeed());
  const auto X = RandomScene(rng, 300);
  const double sigma = 0.5;
  const Instance in =
      MakeInstance(X, {ArcCam(-0.4), ArcCam(0.0), ArcCam(0.4)}, ArcCam(0.2, 35), sigma, 60, rng);
  for (TransferMethod m : {TransferMethod::kAllSeeds, TransferMethod::kPaper}) {
    const TransferResult r = RunMethod(in, m);
    EXPECT_EQ(r.views.size(), 3u);
    EXPECT_EQ(r.pairs.size(), 3u);
    int multi = 0;
    for (const auto& p : r.points)
      multi += p.estimates_kept >= 3;
    EXPECT_GT(multi, static_cast<int>(r.points.size()) / 2) << TransferMethodName(m);
    // Fusing three pairs beats the single pair 0-2 (same seeds).
    const double fused = Rms(Errors(in, r));
    const double single = Rms(Errors(in, RunMethod(in, m, {0, 2})));
    EXPECT_LT(fused, 1.05 * single) << TransferMethodName(m);
  }
}

TEST(Transfer, CorrespondenceTransferMatchesPointTransfer) {
  auto rng = sv::testing::TestRng();
  const auto X = RandomScene(rng, 200);
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 30, rng);
  for (TransferMethod m : kAll) {
    const TransferResult r = RunMethod(in, m);
    for (int k = 0; k < 10; ++k) {
      const PointId id = in.scored[k];
      const auto& pa = in.scene.views[0].points[*in.geometry.views[0].Find(id)];
      const auto& pb = in.scene.views[1].points[*in.geometry.views[1].Find(id)];
      for (int dir = 0; dir < 2; ++dir) {
        const auto t =
            dir == 0 ? TransferCorrespondence(r, in.geometry, 0, {pa.x, pa.y}, 1, {pb.x, pb.y})
                     : TransferCorrespondence(r, in.geometry, 1, {pb.x, pb.y}, 0, {pa.x, pa.y});
        ASSERT_TRUE(t) << TransferMethodName(m);
        EXPECT_LT((t->x - in.truth.at(id)).norm(), kExactPx) << TransferMethodName(m);
      }
    }
  }
}

// A plane's points triangulated once in the pair's reconstruction (TriangulateOnPlane, a mesh's
// work) and projected per request (TransferOnPlane): with the exact homography through four
// noise-free correspondences, each of the four lands on its true novel position, both ways round;
// other methods than all-seeds have no novel camera of the pair and give nothing.
TEST(Transfer, PlanePointsTriangulatedOnceLandOnTheirTruePositions) {
  auto rng = sv::testing::TestRng();
  const auto X = RandomScene(rng, 200);
  const Instance in = MakeInstance(X, {ArcCam(-0.35), ArcCam(0.35)}, ArcCam(0.1, 35), 0.0, 30, rng);
  std::vector<PointId> ids(in.scored.begin(), in.scored.begin() + 4);
  for (int src = 0; src < 2; ++src) {
    const int other = 1 - src;
    std::vector<Eigen::Vector2d> a, b;
    for (PointId id : ids) {
      const auto& ps = in.scene.views[size_t(src)].points[*in.geometry.views[size_t(src)].Find(id)];
      const auto& po =
          in.scene.views[size_t(other)].points[*in.geometry.views[size_t(other)].Find(id)];
      a.emplace_back(ps.x, ps.y);
      b.emplace_back(po.x, po.y);
    }
    // The homography through the four: h33 = 1, an 8x8 solve.
    Eigen::Matrix<double, 8, 8> M;
    Eigen::Matrix<double, 8, 1> rhs;
    for (int i = 0; i < 4; ++i) {
      const double x = a[size_t(i)].x(), y = a[size_t(i)].y(), u = b[size_t(i)].x(),
                   v = b[size_t(i)].y();
      M.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
      M.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
      rhs(2 * i) = u, rhs(2 * i + 1) = v;
    }
    const Eigen::Matrix<double, 8, 1> h = M.fullPivLu().solve(rhs);
    Eigen::Matrix3d H;
    H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
    const std::vector<Eigen::Vector4d> Xp = TriangulateOnPlane(in.geometry, src, other, H, a);
    for (TransferMethod m : kAll) {
      const TransferResult r = RunMethod(in, m);
      const auto n = TransferOnPlane(r, in.geometry, src, other, Xp);
      ASSERT_EQ(n.size(), ids.size());
      for (size_t i = 0; i < ids.size(); ++i) {
        if (m != TransferMethod::kAllSeeds) {
          EXPECT_FALSE(n[i].has_value()) << TransferMethodName(m);
          continue;
        }
        ASSERT_TRUE(n[i].has_value()) << "src " << src << " point " << i;
        EXPECT_LT((*n[i] - in.truth.at(ids[i])).norm(), kExactPx) << "src " << src;
      }
    }
  }
  // No pair of those views: zero points, and nothing transferred.
  const std::vector<Eigen::Vector4d> none =
      TriangulateOnPlane(in.geometry, 0, 7, Eigen::Matrix3d::Identity(), {{1.0, 2.0}});
  ASSERT_EQ(none.size(), 1u);
  EXPECT_TRUE(none[0].isZero());
}

TEST(Transfer, SynthHouseSceneFromTheSynthModule) {
  // Scene-level check on the synthetic house (piecewise planar, occlusion, real visibility).
  synth::SynthOptions so;
  so.render = false;
  so.view.noise_sigma_px = 0.0;
  const synth::SynthScene syn = synth::Synthesize(so);
  const Scene scene = synth::ToScene(syn);
  const SceneGeometry g = ComputeSceneGeometry(scene);
  for (const auto& nv : syn.novel) {
    SCOPED_TRACE(nv.name);
    SeedsDocument doc;
    doc.width = nv.camera.width;
    doc.height = nv.camera.height;
    std::vector<const ViewPoint*> rest;
    for (size_t k = 0; k < nv.points.size(); ++k) {
      if (k % 2 == 0)
        doc.seeds.push_back({nv.points[k].id, nv.points[k].x, nv.points[k].y});
      else
        rest.push_back(&nv.points[k]);
    }
    TransferResult r;
    try {
      r = Transfer(scene, g, doc);
    } catch (const GeometryError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    int checked = 0;
    for (const ViewPoint* p : rest) {
      const auto* t = r.Find(p->id);
      if (!t) continue;
      ASSERT_TRUE(t->valid);
      EXPECT_LT((t->x - Eigen::Vector2d(p->x, p->y)).norm(), kExactPx) << "point " << p->id;
      ++checked;
    }
    EXPECT_GT(checked, 10);
  }
}

}  // namespace
// FindPair is a binary search over the sorted pairs: the same pair in either order as a linear
// search finds it, and nullptr for a pair that shares no point (views 0 and 5 of a wide arc with
// their common points removed from view 5) or a view that does not exist.
TEST(SceneGeometry, FindPairMatchesALinearSearchInEitherOrder) {
  synth::SynthOptions o;
  o.path.num_views = 6;
  o.path.span_deg = 100.0;
  o.render = false;
  o.default_novel_views = false;
  Scene scene = synth::ToScene(synth::Synthesize(o));
  std::set<PointId> in_0;
  for (const ViewPoint& p : scene.views[0].points)
    in_0.insert(p.id);
  auto& pts = scene.views[5].points;
  pts.erase(std::remove_if(pts.begin(), pts.end(),
                           [&](const ViewPoint& p) { return in_0.count(p.id) > 0; }),
            pts.end());
  scene.views[5].edges.clear();
  const SceneGeometry g = ComputeSceneGeometry(scene);
  const std::vector<const PairGeometry*> pairs = g.Pairs();
  ASSERT_TRUE(std::is_sorted(pairs.begin(), pairs.end(), [](const auto* x, const auto* y) {
    return std::pair(x->view_a, x->view_b) < std::pair(y->view_a, y->view_b);
  }));
  int found = 0;
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) {
      const PairGeometry* linear = nullptr;
      for (const PairGeometry* p : pairs)
        if (p->view_a == std::min(a, b) && p->view_b == std::max(a, b)) linear = p;
      EXPECT_EQ(g.FindPair(a, b), linear) << a << " " << b;
      EXPECT_EQ(g.FindPair(a, b), g.FindPair(b, a));
      found += linear != nullptr;
    }
  EXPECT_EQ(g.FindPair(0, 5), nullptr);
  EXPECT_EQ(g.FindPair(2, 99), nullptr);
  EXPECT_EQ(g.FindPair(-1, 0), nullptr);
  EXPECT_EQ(found, 2 * int(pairs.size()));  // a != b in both orders; a == b never.
  EXPECT_EQ(int(pairs.size()), 14);         // 15 pairs of 6 views, less (0, 5).
  ASSERT_EQ(g.pair_keys().size(), pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k)
    EXPECT_EQ(g.pair_keys()[k].shared_points, int(pairs[k]->points.size()));
}

// A lazy geometry fits a pair the first time it is asked for, once, to the same result as the
// eager one: the same F, points and inlier flags; pairs nobody asked for stay unfitted, and
// several threads asking for one pair at once get the one fit.
TEST(SceneGeometry, LazyPairsAreFittedOnFirstUseAsTheEagerOnes) {
  synth::SynthOptions o;
  o.path.num_views = 6;
  o.render = false;
  o.default_novel_views = false;
  o.view.noise_sigma_px = 0.5;
  const Scene scene = synth::ToScene(synth::Synthesize(o));
  const SceneGeometry eager = ComputeSceneGeometry(scene);
  SceneGeometryOptions lazy_options;
  lazy_options.eager = false;
  const SceneGeometry lazy = ComputeSceneGeometry(scene, lazy_options);
  ASSERT_EQ(lazy.pair_keys().size(), 15u);
  EXPECT_EQ(eager.FittedPairs().size(), 15u);
  EXPECT_TRUE(lazy.FittedPairs().empty());
  EXPECT_TRUE(lazy.Warnings().empty());

  std::vector<const PairGeometry*> seen(4, nullptr);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < seen.size(); ++t)
    threads.emplace_back([&, t] { seen[t] = lazy.FindPair(t % 2 ? 4 : 1, t % 2 ? 1 : 4); });
  for (auto& t : threads)
    t.join();
  for (const PairGeometry* p : seen)
    EXPECT_EQ(p, seen[0]);
  ASSERT_EQ(lazy.FittedPairs().size(), 1u);
  EXPECT_EQ(lazy.FittedPairs()[0], seen[0]);

  const PairGeometry& a = *eager.FindPair(1, 4);
  const PairGeometry& b = *seen[0];
  ASSERT_TRUE(a.has_fundamental);
  EXPECT_EQ(a.F_b_from_a, b.F_b_from_a);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i].id, b.points[i].id);
    EXPECT_EQ(a.points[i].inlier, b.points[i].inlier);
  }
  EXPECT_EQ(lazy.Fundamental(4, 1), eager.Fundamental(4, 1));
  EXPECT_EQ(lazy.Pairs().size(), 15u);  // Fits the other 14.
  EXPECT_EQ(lazy.FittedPairs().size(), 15u);
  EXPECT_EQ(lazy.Warnings(), eager.Warnings());
}

}  // namespace sv
