// Pairwise epipolar geometry of a scene's source views, computed once at scene load and cached
// with the scene (paper section 4, stage 1: "Epipolar geometry is then computed between each pair
// ... The average distance of each point to its correspondent epipolar line is displayed").
//
// For every pair of views sharing >= 8 points: F by the normalized 8-point algorithm, refined by
// the gold-standard fit (projective.h), with MAGSAC++ first when the residuals show outliers; the
// epipoles (homogeneous, finite or at infinity); each shared point's distance to its epipolar line
// in both images and an inlier flag (the T-junction detector of the mesh module reads these); a
// GRIC comparison with a homography, which marks pairs that a homography explains as well as F
// (planar scene, pure rotation) as degenerate; and, for non-degenerate pairs, the projective
// reconstruction (cameras, oriented points, point covariances) that the all-seeds transfer reuses
// for every request. Nothing here depends on a request.
//
// A pair is fitted once: at construction (SceneGeometryOptions::eager, the default), or the first
// time FindPair, Fundamental or Pairs asks for it (lazy: a scene of many views then costs only its
// index at load, and each request the pairs it uses; several threads asking at once fit it once).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/geometry/degeneracy.h"
#include "core/geometry/fundamental.h"
#include "core/geometry/homogeneous.h"
#include "core/scene/scene.h"

namespace sv {

struct SceneGeometryOptions {
  int min_shared_points = 8;    // F has 7 dof; 8 for the linear algorithm.
  double outlier_sigmas = 5.0;  // Sampson distance beyond this many sigma: outlier.
  double min_sigma_px = 0.05;   // Floor of the noise scale in thresholds (exact synthetic data).
  // Fit every pair at construction (in parallel). Off: each pair on first use (see above).
  bool eager = true;
};

// Per source view: the Hartley normalization of its points and an id -> index map.
struct ViewFrame {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  // x_norm = T x_pix
  std::unordered_map<PointId, int> index;           // id -> index into SceneView::points
  std::optional<int> Find(PointId id) const {
    auto it = index.find(id);
    if (it == index.end()) return std::nullopt;
    return it->second;
  }
};

struct PairPoint {
  PointId id = 0;
  int index_a = -1;  // into views[view_a].points
  int index_b = -1;
  EpipolarResidual residual;  // px, to the epipolar lines of the final F
  double sampson_px = 0.0;
  bool inlier = false;
};

struct PairGeometry {
  int view_a = -1;  // view_a < view_b
  int view_b = -1;
  std::vector<PairPoint> points;  // every shared point, ascending id

  bool has_fundamental = false;  // >= min_shared_points and the fit succeeded
  Eigen::Matrix3d F_b_from_a = Eigen::Matrix3d::Zero();  // x_b^T F x_a = 0, px, unit norm
  Epipoles epipoles;  // in_a: image of b's centre; in_b: image of a's centre (unit, homogeneous)
  double sigma_px = 0.0;  // noise estimate from the gold-standard residual
  // Sampson distance beyond which a point is an outlier (outlier_sigmas x the robust noise).
  double outlier_threshold_px = 0.0;
  double rms_epipolar_px = 0.0;  // RMS over inliers of both epipolar distances
  int num_inliers = 0;  // Detected (not guided, ViewPoint::guided) points within the threshold.
  bool robust_used = false;  // MAGSAC++ ran (outliers were present)

  // Model selection: degenerate = a homography explains the inliers as well as F.
  bool degenerate = false;
  ModelComparison model;
  Eigen::Matrix3d H_b_from_a = Eigen::Matrix3d::Identity();
  double homography_rms_px = 0.0;

  // Projective reconstruction (has_fundamental && !degenerate): x_a_pix ~ P_a X, x_b_pix ~ P_b X;
  // X[i] for points[i] (zero for outliers), unit norm, oriented (positive third coordinate of P X
  // in both cameras for consistent points); X_covariance[i] in px^2 units (sigma_px^2 included),
  // conditional on the cameras.
  Matrix34d P_a = Matrix34d::Zero();
  Matrix34d P_b = Matrix34d::Zero();
  std::vector<Eigen::Vector4d> X;
  std::vector<Eigen::Matrix4d> X_covariance;

  bool HasReconstruction() const { return has_fundamental && !degenerate && !X.empty(); }
  // Index of `id` in points (binary search), or nullopt.
  std::optional<size_t> Find(PointId id) const;
};

// A pair of views that share points, before or after its fit.
struct PairKey {
  int view_a = -1;  // view_a < view_b
  int view_b = -1;
  int shared_points = 0;
};

class LazyPairs;

struct SceneGeometry {
  std::vector<ViewFrame> views;
  double compute_ms = 0.0;  // Construction: the index, and every pair's fit when eager.

  // Every pair a < b sharing at least one point, sorted by (view_a, view_b), fitted or not.
  const std::vector<PairKey>& pair_keys() const;
  // The pair of views a and b in either order (fitted now if it was not yet), or nullptr when
  // they share no point. Thread-safe.
  const PairGeometry* FindPair(int a, int b) const;
  // F_to_from (x_to^T F x_from = 0, px) when the pair has a fundamental matrix.
  std::optional<Eigen::Matrix3d> Fundamental(int from, int to) const;
  // Every pair in pair_keys() order, fitting those not fitted yet (in parallel).
  std::vector<const PairGeometry*> Pairs() const;
  // The pairs fitted so far, in pair_keys() order (what a lazy scene holds; its summary).
  std::vector<const PairGeometry*> FittedPairs() const;
  // The warnings of the pairs fitted so far, in pair order.
  std::vector<std::string> Warnings() const;

 private:
  friend SceneGeometry ComputeSceneGeometry(const Scene& scene,
                                            const SceneGeometryOptions& options);
  // Shared by copies: a pair fitted through one copy is fitted for all.
  std::shared_ptr<const LazyPairs> pairs_;
};

SceneGeometry ComputeSceneGeometry(const Scene& scene, const SceneGeometryOptions& options = {});

}  // namespace sv
