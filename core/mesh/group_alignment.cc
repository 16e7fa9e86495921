#include "core/mesh/group_alignment.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace sv::mesh {
namespace {

// Bilinear value of a CV_32F image at (x, y), pixel centres at integers; false outside.
inline bool Sample(const cv::Mat& m, double x, double y, float* out) {
  if (!(x >= 0.0 && y >= 0.0 && x <= m.cols - 1.0 && y <= m.rows - 1.0)) return false;
  const int x0 = std::min(int(x), m.cols - 2 < 0 ? 0 : m.cols - 2);
  const int y0 = std::min(int(y), m.rows - 2 < 0 ? 0 : m.rows - 2);
  const float fx = float(x - x0), fy = float(y - y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(std::min(y0 + 1, m.rows - 1));
  const int x1 = std::min(x0 + 1, m.cols - 1);
  const float a = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float b = r1[x0] + fx * (r1[x1] - r1[x0]);
  *out = a + fy * (b - a);
  return true;
}

// Up to eight of a group's vertices spread over it: all of them up to eight, else the extremes
// along four directions (where the plan transfers the group's plane).
std::vector<Eigen::Vector2d> PlanePoints(const ViewTessellation& tess,
                                         const std::vector<int>& verts) {
  std::vector<int> picks = verts;
  if (verts.size() > 8) {
    picks.clear();
    for (const Eigen::Vector2d& d : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1),
                                     Eigen::Vector2d(1, 1), Eigen::Vector2d(1, -1)}) {
      int lo = verts[0], hi = verts[0];
      for (int v : verts) {
        const double p = d.dot(tess.vertices[size_t(v)].x_in_src);
        if (p < d.dot(tess.vertices[size_t(lo)].x_in_src)) lo = v;
        if (p > d.dot(tess.vertices[size_t(hi)].x_in_src)) hi = v;
      }
      picks.push_back(lo);
      picks.push_back(hi);
    }
    std::sort(picks.begin(), picks.end());
    picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
  }
  std::vector<Eigen::Vector2d> x;
  for (int v : picks)
    x.push_back(tess.vertices[size_t(v)].x_in_src);
  return x;
}

double Median(std::vector<double>* v) {
  if (v->empty()) return 0.0;
  const auto mid = v->begin() + long(v->size() / 2);
  std::nth_element(v->begin(), mid, v->end());
  return *mid;
}

}  // namespace

AlignmentImage MakeAlignmentImage(const cv::Mat& grey_u8, double blur_sigma_px) {
  AlignmentImage out;
  if (grey_u8.empty()) return out;
  grey_u8.convertTo(out.grey, CV_32F);
  if (blur_sigma_px > 0) cv::GaussianBlur(out.grey, out.grey, cv::Size(0, 0), blur_sigma_px);
  // Central differences (Sobel with ksize 1 is [-1 0 1]; halved).
  cv::Sobel(out.grey, out.dx, CV_32F, 1, 0, 1, 0.5);
  cv::Sobel(out.grey, out.dy, CV_32F, 0, 1, 1, 0.5);
  return out;
}

std::optional<AlignmentResult> AlignPlaneHomography(
    const AlignmentImage& v, const AlignmentImage& w, const std::vector<Eigen::Vector2i>& samples_v,
    const Eigen::Matrix3d& w_from_v_start, const std::vector<Eigen::Vector2d>& corners_v,
    const std::vector<Eigen::Vector2d>& corners_w, double corner_sigma_px,
    const GroupAlignmentOptions& options) {
  const size_t n = samples_v.size();
  if (int(n) < options.min_samples || v.grey.empty() || w.grey.empty() ||
      corners_v.size() != corners_w.size())
    return std::nullopt;
  // Sample coordinates centred and scaled to about unit size (conditions the normal equations).
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : samples_v)
    c += p.cast<double>();
  c /= double(n);
  double spread = 0.0;
  for (const auto& p : samples_v)
    spread += (p.cast<double>() - c).squaredNorm();
  spread = std::sqrt(spread / double(n));
  if (!(spread > 1.0)) return std::nullopt;
  const double s = 1.0 / spread;
  Eigen::Matrix3d N;
  N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  Eigen::Matrix3d G = w_from_v_start * N.inverse();  // Normalized v -> pixels of w.
  if (!(std::abs(G(2, 2)) > 1e-12) || !G.allFinite()) return std::nullopt;
  G /= G(2, 2);

  std::vector<Eigen::Vector2d> uv(n);
  std::vector<float> T(n);
  for (size_t i = 0; i < n; ++i) {
    uv[i] = (N * samples_v[i].cast<double>().homogeneous()).head<2>();
    T[i] = v.grey.at<float>(samples_v[i].y(), samples_v[i].x());
  }
  std::vector<Eigen::Vector2d> cuv(corners_v.size());
  for (size_t k = 0; k < corners_v.size(); ++k)
    cuv[k] = (N * corners_v[k].homogeneous()).head<2>();
  const double prior_w = 1.0 / std::max(1e-6, corner_sigma_px * corner_sigma_px);

  std::vector<double> weight(n, 1.0), r(n, 0.0), abs_r;
  std::vector<float> gx(n), gy(n);
  std::vector<char> valid(n, 0);
  std::vector<double> X(n), Y(n), den(n);
  AlignmentResult out;
  double scale = 0.0, inliers = 0.0;
  const auto map = [&](const Eigen::Matrix3d& M, const Eigen::Vector2d& p, double* x, double* y,
                       double* d) {
    *d = M(2, 0) * p.x() + M(2, 1) * p.y() + M(2, 2);
    *x = (M(0, 0) * p.x() + M(0, 1) * p.y() + M(0, 2)) / *d;
    *y = (M(1, 0) * p.x() + M(1, 1) * p.y() + M(1, 2)) / *d;
  };
  for (int it = 0; it < options.max_iterations; ++it) {
    // Warp, then the photometric gain and offset (weighted least squares).
    double sww = 0, swt = 0, swtt = 0, swi = 0, swti = 0;
    size_t num_valid = 0;
    std::vector<float> I(n);
    for (size_t i = 0; i < n; ++i) {
      map(G, uv[i], &X[i], &Y[i], &den[i]);
      valid[i] = den[i] > 0 && Sample(w.grey, X[i], Y[i], &I[i]) &&
                 Sample(w.dx, X[i], Y[i], &gx[i]) && Sample(w.dy, X[i], Y[i], &gy[i]);
      if (!valid[i]) continue;
      ++num_valid;
      const double q = weight[i];
      sww += q;
      swt += q * T[i];
      swtt += q * T[i] * T[i];
      swi += q * I[i];
      swti += q * T[i] * I[i];
    }
    if (int(num_valid) < options.min_samples) return std::nullopt;
    const double det = swtt * sww - swt * swt;
    double gain = 1.0, offset = 0.0;
    if (det > 1e-9 * std::max(1.0, swtt * sww)) {
      gain = (swti * sww - swt * swi) / det;
      offset = (swi - gain * swt) / sww;
    }
    if (!(gain > 0.2 && gain < 5.0)) gain = 1.0, offset = (swi - swt) / std::max(sww, 1e-12);
    abs_r.clear();
    for (size_t i = 0; i < n; ++i)
      if (valid[i]) {
        r[i] = I[i] - (gain * T[i] + offset);
        abs_r.push_back(std::abs(r[i]));
      }
    // Robust scale (MAD), floored at the quantization of 8-bit grey levels.
    scale = std::max(0.3, 1.4826 * Median(&abs_r));
    const double bound = 4.685 * scale;
    size_t in = 0;
    Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> b = Eigen::Matrix<double, 8, 1>::Zero();
    const double inv_s2 = 1.0 / (scale * scale);
    for (size_t i = 0; i < n; ++i) {
      if (!valid[i] || std::abs(r[i]) >= bound) {
        weight[i] = 0.0;
        continue;
      }
      ++in;
      const double t = r[i] / bound;
      weight[i] = (1 - t * t) * (1 - t * t);
      const double u = uv[i].x(), vv = uv[i].y(), d = den[i];
      const double ex = gx[i] / d, ey = gy[i] / d;
      const double ez = -(gx[i] * X[i] + gy[i] * Y[i]) / d;
      Eigen::Matrix<double, 8, 1> J;
      J << ex * u, ex * vv, ex, ey * u, ey * vv, ey, ez * u, ez * vv;
      const double q = weight[i] * inv_s2;
      A.selfadjointView<Eigen::Lower>().rankUpdate(J, q);
      b += q * r[i] * J;
    }
    inliers = double(in) / double(n);
    for (size_t k = 0; k < cuv.size(); ++k) {
      double x, y, d;
      map(G, cuv[k], &x, &y, &d);
      if (!(std::abs(d) > 1e-12)) return std::nullopt;
      const double u = cuv[k].x(), vv = cuv[k].y();
      Eigen::Matrix<double, 8, 1> Jx, Jy;
      Jx << u / d, vv / d, 1 / d, 0, 0, 0, -x * u / d, -x * vv / d;
      Jy << 0, 0, 0, u / d, vv / d, 1 / d, -y * u / d, -y * vv / d;
      A.selfadjointView<Eigen::Lower>().rankUpdate(Jx, prior_w);
      A.selfadjointView<Eigen::Lower>().rankUpdate(Jy, prior_w);
      b += prior_w * ((x - corners_w[k].x()) * Jx + (y - corners_w[k].y()) * Jy);
    }
    Eigen::Matrix<double, 8, 8> Af = A.selfadjointView<Eigen::Lower>();
    Af.diagonal() *= 1.0 + 1e-6;
    const Eigen::Matrix<double, 8, 1> delta = Af.ldlt().solve(-b);
    if (!delta.allFinite()) return std::nullopt;
    Eigen::Matrix3d G_new = G;
    G_new(0, 0) += delta(0), G_new(0, 1) += delta(1), G_new(0, 2) += delta(2);
    G_new(1, 0) += delta(3), G_new(1, 1) += delta(4), G_new(1, 2) += delta(5);
    G_new(2, 0) += delta(6), G_new(2, 1) += delta(7);
    // Converged when no corner moves by more than options.converged_px.
    double moved = 0.0;
    for (const auto& p : cuv) {
      double x0, y0, d0, x1, y1, d1;
      map(G, p, &x0, &y0, &d0);
      map(G_new, p, &x1, &y1, &d1);
      moved = std::max(moved, std::hypot(x1 - x0, y1 - y0));
    }
    G = G_new;
    out.iterations = it + 1;
    if (moved < options.converged_px) break;
  }
  out.w_from_v = G * N;
  out.samples = int(n);
  out.inlier_fraction = inliers;
  out.residual_grey = scale;
  if (!out.w_from_v.allFinite() || inliers < options.min_inliers) return std::nullopt;
  // Consistent with the corners: their RMS distance within the tolerance, none beyond twice it
  // (hand-clicked corners of recessed windows lie off a facade's plane by a pixel or two; the
  // largest Merton College facade, 199 corners, has its worst corner at 3 px).
  const double tol = std::max(options.min_px, options.sigmas * corner_sigma_px);
  double worst = 0.0, ss = 0.0;
  for (size_t k = 0; k < corners_v.size(); ++k) {
    const Eigen::Vector3d y = out.w_from_v * corners_v[k].homogeneous();
    if (!(y.z() > 0)) return std::nullopt;
    const double e = (y.hnormalized() - corners_w[k]).norm();
    worst = std::max(worst, e);
    ss += e * e;
  }
  out.corner_rms_px = std::sqrt(ss / double(std::max<size_t>(1, corners_v.size())));
  if (out.corner_rms_px > tol || worst > 2.0 * tol) return std::nullopt;
  return out;
}

int AlignPlanarGroups(const ViewTessellation& tess, const AlignmentImage& v,
                      const std::vector<ConsistencyPartner>& partners,
                      const std::vector<AlignmentImage>& partner_images, PlanarGroups* groups,
                      const GroupAlignmentOptions& options) {
  groups->w_from_v.assign(groups->vertices.size(), std::nullopt);
  groups->plane_points.assign(groups->vertices.size(), {});
  groups->aligned = 0;
  if (groups->partner < 0 || size_t(groups->partner) >= partners.size() ||
      partner_images.size() != partners.size() || v.grey.empty())
    return 0;
  const ConsistencyPartner& part = partners[size_t(groups->partner)];
  const AlignmentImage& w = partner_images[size_t(groups->partner)];
  if (w.grey.empty()) return 0;
  std::vector<std::vector<int>> triangles(groups->vertices.size());
  for (size_t t = 0; t < groups->group_of_triangle.size(); ++t)
    if (groups->group_of_triangle[t] >= 0)
      triangles[size_t(groups->group_of_triangle[t])].push_back(int(t));
  const int inset = std::max(0, int(std::lround(options.inset_px)));
  const cv::Mat kernel =
      cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * inset + 1, 2 * inset + 1));
  std::vector<Eigen::Vector2d> cv_, cw_;
  std::vector<Eigen::Vector2i> samples;
  for (size_t g = 0; g < groups->vertices.size(); ++g) {
    GroupCorners(tess, groups->vertices[g], part, &cv_, &cw_);
    const auto start = FitHomography(cv_, cw_);
    if (!start) continue;
    // The group's pixels: its triangles rasterized in its bounding box, shrunk by the inset.
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int t : triangles[g])
      for (int k : tess.triangles[size_t(t)].v) {
        const Eigen::Vector2d& p = tess.vertices[size_t(k)].x_in_src;
        x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y());
        x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
      }
    const int bx0 = std::max(0, int(std::floor(x0))), by0 = std::max(0, int(std::floor(y0)));
    const int bx1 = std::min(v.grey.cols - 1, int(std::ceil(x1)));
    const int by1 = std::min(v.grey.rows - 1, int(std::ceil(y1)));
    if (bx1 - bx0 < 2 * inset + 2 || by1 - by0 < 2 * inset + 2) continue;
    cv::Mat mask = cv::Mat::zeros(by1 - by0 + 1, bx1 - bx0 + 1, CV_8U);
    constexpr int kShift = 4;  // Sub-pixel vertex positions, 1/16 px.
    for (int t : triangles[g]) {
      cv::Point pts[3];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d& p = tess.vertices[size_t(tess.triangles[size_t(t)].v[k])].x_in_src;
        pts[k] = cv::Point(int(std::lround((p.x() - bx0) * (1 << kShift))),
                           int(std::lround((p.y() - by0) * (1 << kShift))));
      }
      cv::fillConvexPoly(mask, pts, 3, cv::Scalar(255), cv::LINE_8, kShift);
    }
    if (inset > 0)
      cv::erode(mask, mask, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    const int count = cv::countNonZero(mask);
    if (count < options.min_samples) continue;
    const int stride = std::max(1, (count + options.max_samples - 1) / options.max_samples);
    samples.clear();
    int seen = 0;
    for (int y = 0; y < mask.rows; ++y) {
      const uchar* row = mask.ptr<uchar>(y);
      for (int x = 0; x < mask.cols; ++x)
        if (row[x] && seen++ % stride == 0) samples.emplace_back(x + bx0, y + by0);
    }
    const auto aligned =
        AlignPlaneHomography(v, w, samples, start->dst_from_src, cv_, cw_, part.sigma_px, options);
    if (!aligned) continue;
    groups->w_from_v[g] = aligned->w_from_v;
    groups->plane_points[g] = PlanePoints(tess, groups->vertices[g]);
    ++groups->aligned;
  }
  return groups->aligned;
}

}  // namespace sv::mesh
