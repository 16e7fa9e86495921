#include "core/photos/corner_matching.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "core/geometry/fundamental.h"
#include "core/geometry/homography.h"
#include "core/matching/warped_window.h"
#include "core/photos/point_grid.h"

namespace sv::photos {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

// The Delaunay triangles of the support in a, each with the plane homography b_from_a of eq. (2).
class LocalPlanes {
 public:
  LocalPlanes(const cv::Mat& grey_a, const cv::Mat& grey_b,
              const std::vector<Eigen::Vector2d>& in_a, const std::vector<Eigen::Vector2d>& in_b,
              const Eigen::Matrix3d& F_b_from_a, double max_outside_px)
      : in_a_(in_a),
        in_b_(in_b),
        max_outside_px_(max_outside_px),
        tri_grid_(kCell, grey_a.cols, grey_a.rows),
        vertex_grid_(kCell, grey_a.cols, grey_a.rows) {
    const Epipoles e = FundamentalEpipoles(F_b_from_a);
    N_a_ = matching::ImageNormalizer(grey_a);
    N_b_ = matching::ImageNormalizer(grey_b);
    N_b_inv_ = N_b_.inverse();
    e_a_ = N_a_ * e.in_a;
    e_b_ = N_b_ * e.in_b;
    if (in_a.size() < 3) return;
    cv::Subdiv2D subdiv(cv::Rect(-4, -4, grey_a.cols + 8, grey_a.rows + 8));
    std::map<std::pair<float, float>, int> index;
    for (size_t i = 0; i < in_a.size(); ++i) {
      const cv::Point2f p(float(in_a[i].x()), float(in_a[i].y()));
      if (p.x < -4 || p.y < -4 || p.x >= grey_a.cols + 4 || p.y >= grey_a.rows + 4) continue;
      if (!index.emplace(std::make_pair(p.x, p.y), int(i)).second) continue;
      subdiv.insert(p);
    }
    std::vector<cv::Vec6f> list;
    subdiv.getTriangleList(list);
    for (const cv::Vec6f& t : list) {
      std::array<int, 3> v{};
      bool ok = true;
      for (int k = 0; k < 3 && ok; ++k) {
        auto it = index.find({t[2 * k], t[2 * k + 1]});
        ok = it != index.end();
        if (ok) v[size_t(k)] = it->second;
      }
      if (!ok || Cross(in_a[size_t(v[0])], in_a[size_t(v[1])], in_a[size_t(v[2])]) == 0.0) continue;
      const int ti = int(tris_.size());
      tris_.push_back(v);
      Eigen::Vector2d lo = in_a[size_t(v[0])], hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = lo.cwiseMin(in_a[size_t(v[size_t(k)])]);
        hi = hi.cwiseMax(in_a[size_t(v[size_t(k)])]);
      }
      for (double y = std::floor(lo.y() / kCell) * kCell; y <= hi.y() + kCell; y += kCell)
        for (double x = std::floor(lo.x() / kCell) * kCell; x <= hi.x() + kCell; x += kCell)
          if (x <= hi.x() && y <= hi.y()) tri_grid_.Add({x + 0.5 * kCell, y + 0.5 * kCell}, ti);
      for (int k = 0; k < 3; ++k)
        vertex_grid_.Add(in_a[size_t(v[size_t(k)])], ti);
    }
    H_.resize(tris_.size());
    H_done_.assign(tris_.size(), false);
  }

  // The homography b_from_a of the plane around x (pixels), or nullopt.
  std::optional<Eigen::Matrix3d> At(const Eigen::Vector2d& x) {
    int found = -1;
    tri_grid_.ForNear(x, 0.0, [&](int t) {
      if (found >= 0) return;
      const auto& v = tris_[size_t(t)];
      const Eigen::Vector2d &p0 = in_a_[size_t(v[0])], &p1 = in_a_[size_t(v[1])],
                            &p2 = in_a_[size_t(v[2])];
      const double area = Cross(p0, p1, p2);
      const double l0 = Cross(p1, p2, x) / area, l1 = Cross(p2, p0, x) / area,
                   l2 = Cross(p0, p1, x) / area;
      if (l0 >= -1e-9 && l1 >= -1e-9 && l2 >= -1e-9) found = t;
    });
    if (found < 0) {
      // Outside the hull: the plane of a triangle at the nearest support point.
      double best = max_outside_px_ * max_outside_px_;
      vertex_grid_.ForNear(x, max_outside_px_, [&](int t) {
        for (int k = 0; k < 3; ++k) {
          const double d2 = (in_a_[size_t(tris_[size_t(t)][size_t(k)])] - x).squaredNorm();
          if (d2 < best || (d2 == best && t < found)) {
            best = d2;
            found = t;
          }
        }
      });
    }
    if (found < 0) return std::nullopt;
    if (!H_done_[size_t(found)]) {
      H_done_[size_t(found)] = true;
      std::array<Eigen::Vector3d, 3> pa, pb;
      for (int k = 0; k < 3; ++k) {
        const int i = tris_[size_t(found)][size_t(k)];
        pa[size_t(k)] = N_a_ * in_a_[size_t(i)].homogeneous();
        pb[size_t(k)] = N_b_ * in_b_[size_t(i)].homogeneous();
      }
      if (const auto Hn = PlaneHomography(pa, pb, e_a_, e_b_))
        H_[size_t(found)] = N_b_inv_ * *Hn * N_a_;
    }
    return H_[size_t(found)];
  }

 private:
  static constexpr double kCell = 32.0;
  const std::vector<Eigen::Vector2d>& in_a_;
  const std::vector<Eigen::Vector2d>& in_b_;
  double max_outside_px_;
  std::vector<std::array<int, 3>> tris_;
  PointGrid tri_grid_, vertex_grid_;
  std::vector<std::optional<Eigen::Matrix3d>> H_;
  std::vector<bool> H_done_;
  Eigen::Matrix3d N_a_, N_b_, N_b_inv_;
  Eigen::Vector3d e_a_, e_b_;
};

struct Scored {
  int a = -1, b = -1;
  double score = -2.0;
};

}  // namespace

std::vector<CornerMatch> MatchCorners(const cv::Mat& grey_a, const cv::Mat& grey_b,
                                      const std::vector<Eigen::Vector2d>& corners_a,
                                      const std::vector<Eigen::Vector2d>& corners_b,
                                      const Eigen::Matrix3d& F_b_from_a,
                                      const std::vector<Eigen::Vector2d>& support_a,
                                      const std::vector<Eigen::Vector2d>& support_b,
                                      const CornerMatchOptions& o, CornerMatchStats* stats_out) {
  CV_Assert(grey_a.type() == CV_32F && grey_b.type() == CV_32F);
  CornerMatchStats stats;
  LocalPlanes planes(grey_a, grey_b, support_a, support_b, F_b_from_a, o.max_outside_px);
  PointGrid grid_b(16.0, grey_b.cols, grey_b.rows);
  for (size_t j = 0; j < corners_b.size(); ++j)
    grid_b.Add(corners_b[j], int(j));

  const int r = o.patch_radius;
  std::vector<double> wb;  // b's samples, reused by every correlation
  // Per corner of either view, its best and runner-up score.
  std::vector<Scored> best_a(corners_a.size()), best_b(corners_b.size());
  std::vector<double> second_a(corners_a.size(), -2.0), second_b(corners_b.size(), -2.0);
  const auto offer = [](Scored* best, double* second, const Scored& s) {
    if (s.score > best->score) {
      *second = best->score;
      *best = s;
    } else {
      *second = std::max(*second, s.score);
    }
  };
  std::vector<int> cand;
  for (size_t i = 0; i < corners_a.size(); ++i) {
    ++stats.corners;
    const Eigen::Vector2d& x = corners_a[i];
    if (x.x() < r || x.y() < r || x.x() > grey_a.cols - 1 - r || x.y() > grey_a.rows - 1 - r) {
      ++stats.no_plane;
      continue;
    }
    const auto H = planes.At(x);
    if (!H) {
      ++stats.no_plane;
      continue;
    }
    const std::optional<matching::WarpedWindow> window =
        matching::MakeWarpedWindow(grey_a, x, *H, r);
    if (!window) {
      ++stats.no_plane;
      continue;
    }
    if (window->Contrast() < o.min_contrast) {
      ++stats.flat;
      continue;
    }
    const Eigen::Vector2d q = window->centre;
    const Eigen::Vector3d l = F_b_from_a * x.homogeneous();
    const double norm = l.head<2>().norm();
    if (!(norm > 0.0)) {
      ++stats.no_plane;
      continue;
    }
    const Eigen::Vector2d n = l.head<2>() / norm;
    const Eigen::Vector2d dir(-n.y(), n.x());
    const Eigen::Vector2d foot = q - (l.dot(q.homogeneous()) / norm) * n;
    cand.clear();
    grid_b.ForNear(foot, o.search_px + o.band_px, [&](int j) {
      const Eigen::Vector2d& y = corners_b[size_t(j)];
      if (std::abs(l.dot(y.homogeneous())) / norm <= o.band_px &&
          std::abs(dir.dot(y - foot)) <= o.search_px)
        cand.push_back(j);
    });
    if (cand.empty()) {
      ++stats.no_candidate;
      continue;
    }
    std::sort(cand.begin(), cand.end());
    for (int j : cand) {
      const std::optional<double> ncc =
          matching::Correlate(*window, grey_b, corners_b[size_t(j)], &wb);
      if (!ncc) continue;
      const Scored s{int(i), j, *ncc};
      offer(&best_a[i], &second_a[i], s);
      offer(&best_b[size_t(j)], &second_b[size_t(j)], s);
    }
  }
  std::vector<CornerMatch> out;
  for (size_t i = 0; i < corners_a.size(); ++i) {
    const Scored& s = best_a[i];
    if (s.a < 0) continue;
    if (s.score < o.min_ncc) {
      ++stats.low_score;
      continue;
    }
    const Scored& back = best_b[size_t(s.b)];
    if (back.a != s.a || s.score - second_a[i] < o.min_margin ||
        s.score - second_b[size_t(s.b)] < o.min_margin) {
      ++stats.ambiguous;
      continue;
    }
    out.push_back({s.a, s.b, s.score});
    ++stats.matched;
  }
  if (stats_out) *stats_out = stats;
  return out;
}

namespace {

// F refitted to corner matches: MAGSAC++ within `threshold_px`, then the robust noise of the
// matches about it (1.4826 x the median Sampson distance of those within the bound).
struct Refit {
  bool ok = false;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  double sigma_px = 0.0;
};

Refit RefitFundamental(const std::vector<Eigen::Vector2d>& xa,
                       const std::vector<Eigen::Vector2d>& xb, double threshold_px,
                       int min_inliers) {
  Refit r;
  if (int(xa.size()) < min_inliers) return r;
  std::vector<std::uint8_t> in;
  const auto F = EstimateFundamentalMagsac(xa, xb, threshold_px, &in);
  if (!F) return r;
  std::vector<double> d;
  for (size_t k = 0; k < xa.size(); ++k) {
    const double s = SampsonDistance(*F, xa[k], xb[k]);
    if (s <= threshold_px) d.push_back(s);
  }
  if (int(d.size()) < min_inliers) return r;
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  r.ok = true;
  r.F = *F;
  r.sigma_px = 1.4826 * d[d.size() / 2];
  return r;
}

}  // namespace

GuidedPairMatching MatchPairCorners(const cv::Mat& grey_a, const cv::Mat& grey_b,
                                    const std::vector<Eigen::Vector2d>& corners_a,
                                    const std::vector<Eigen::Vector2d>& corners_b,
                                    const SeedPairGeometry& seed, const CornerMatchOptions& options,
                                    double track_sigmas, double min_threshold_px, int min_inliers) {
  GuidedPairMatching out;
  CornerMatchOptions first = options;
  first.band_px = std::max(options.band_px, track_sigmas * seed.rms_px);
  const std::vector<CornerMatch> m1 = MatchCorners(
      grey_a, grey_b, corners_a, corners_b, seed.F_b_from_a, seed.inliers_a, seed.inliers_b, first);
  out.first_pass = int(m1.size());
  std::vector<Eigen::Vector2d> xa, xb;
  for (const CornerMatch& m : m1) {
    xa.push_back(corners_a[size_t(m.a)]);
    xb.push_back(corners_b[size_t(m.b)]);
  }
  const Refit r1 = RefitFundamental(xa, xb, first.band_px, min_inliers);
  if (!r1.ok) {
    out.note = "only " + std::to_string(m1.size()) +
               " corners matched along the epipolar lines (too few to refit F)";
    return out;
  }
  const double threshold = std::max(min_threshold_px, track_sigmas * r1.sigma_px);
  std::vector<Eigen::Vector2d> sa = seed.inliers_a, sb = seed.inliers_b;
  for (size_t k = 0; k < xa.size(); ++k)
    if (SampsonDistance(r1.F, xa[k], xb[k]) <= threshold) {
      sa.push_back(xa[k]);
      sb.push_back(xb[k]);
    }
  CornerMatchOptions second = options;
  second.band_px = threshold;
  const std::vector<CornerMatch> m2 =
      MatchCorners(grey_a, grey_b, corners_a, corners_b, r1.F, sa, sb, second, &out.stats);
  xa.clear();
  xb.clear();
  for (const CornerMatch& m : m2) {
    xa.push_back(corners_a[size_t(m.a)]);
    xb.push_back(corners_b[size_t(m.b)]);
  }
  const Refit r2 = RefitFundamental(xa, xb, threshold, min_inliers);
  if (!r2.ok) {
    out.note = "only " + std::to_string(m2.size()) + " corners matched in the refitted band";
    return out;
  }
  out.ok = true;
  out.F_b_from_a = r2.F;
  out.sigma_px = r2.sigma_px;
  out.threshold_px = std::max(min_threshold_px, track_sigmas * r2.sigma_px);
  double sum2 = 0.0;
  for (size_t k = 0; k < m2.size(); ++k) {
    if (SampsonDistance(r2.F, xa[k], xb[k]) > out.threshold_px) continue;
    const EpipolarResidual res = EpipolarDistances(r2.F, xa[k], xb[k]);
    out.matches.push_back(m2[k]);
    sum2 += res.in_a * res.in_a + res.in_b * res.in_b;
  }
  out.rms_px = out.matches.empty() ? 0.0 : std::sqrt(sum2 / (2.0 * double(out.matches.size())));
  return out;
}

}  // namespace sv::photos
