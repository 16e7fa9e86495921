// The transfer engine: every source point's position in a novel view specified only by seed
// points (paper sections 3.3, 5.1, 5.2), without calibration or Euclidean reconstruction.
//
// API summary
//   Scene load (once, cache it with the scene):
//     SceneGeometry g = ComputeSceneGeometry(scene);             // scene_geometry.h
//   Per request:
//     SeedsDocument doc = ParseSeedsDocument(json, "request body");  // seeds.h, InputError
//     TransferResult r = Transfer(scene, g, doc, options);            // GeometryError refusals
//     nlohmann::json report = TransferReportToJson(r);                // report.h
//   or all three at once for the HTTP server / CLI: RunTransferRequest(scene, g, json, options).
//   For the mesh module, from a TransferResult:
//     r.points[i]           transferred position (homogeneous and pixels), sigma, candidates
//     r.sources[k]          F_novel_from_src and both epipoles (homogeneous) per used source view
//     g.FindPair(a, b)->points  per-pair epipolar residuals (T-junction detection)
//     TransferCorrespondence(r, g, src, x_src, other, x_other)  any (x_src, x_other) pair, e.g.
//                           a T-junction and the support/epipolar-line intersection (sec. 5.3.1)
//
// Methods (TransferOptions::method, or the document's "method"):
//   kAllSeeds ("all-seeds", default; goes beyond the paper): for each source pair, the novel view's
//     projective camera in the pair's reconstruction frame, fitted to ALL seeds: robust DLT
//     resection, then a joint maximum-likelihood refinement of that camera and the seeds' 3-D
//     points against their observations in all three images (bundle.h). Each point is then
//     x_novel ~ P_novel X. Projective depth (eq. 3-4) is a coordinate of this same projective
//     reconstruction (basis + epipole = a projective frame), so this is the paper's transfer with
//     the basis noise averaged over every seed instead of four. Needs >= 6 seeds per pair, not
//     coplanar. sigma from first-order propagation of both covariances.
//   kPaper ("paper", section 5.2): F between the novel view and each source from the seeds; per
//     source pair the best projection bases (4 seeds, non-coplanar, no three collinear with the
//     epipole in any image, scored by their mean epipolar distance); projective depth as the cross
//     ratio (epipole, H1 p, H2 p, p) on the epipolar line; the closed-form point with the same
//     cross ratio on the novel epipolar line; one estimate per (ordered pair, basis); fusion. Needs
//     >= 8 seeds per source view (F) and 4 of them non-coplanar.
//   kEpipolar ("epipolar", baseline): intersection of the two novel epipolar lines (F from seeds).
//     Breaks down when the novel centre is on the line through two source centres.
// Pairs that a homography explains (planar scene, pure rotation: PairGeometry::degenerate) are
// transferred by a homography per source view fitted to the seeds, whatever the method ("model
// only what a scene needs"; >= 4 seeds).
//
// Default sources (when neither options nor document name them): every view sharing at least the
// method's minimum number of seeds, most seeds first, at most TransferOptions::max_auto_sources
// (4): cost grows with the number of pairs.
//
// Per-request cost (P points, S seeds, V sources): scene-load data are reused; all-seeds is
// O(S) per pair for the fit plus O(P) for the projection; the paper's basis search scores
// C(20, 4) = 4845 quadruples of a 20-seed stratified pool and tests at most
// TransferOptions::max_basis_tests (2000) of them, cheapest first, per pair; the search usually
// stops after the first few valid ones (max_bases), then O(P * bases) transfers.
#pragma once

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/homogeneous.h"
#include "core/scene/scene.h"
#include "core/transfer/scene_geometry.h"
#include "core/transfer/seeds.h"

namespace sv {

enum class TransferMethod { kAllSeeds, kPaper, kEpipolar };
const char* TransferMethodName(TransferMethod m);
// "all-seeds", "paper", "epipolar"; InputError naming `field` otherwise.
TransferMethod ParseTransferMethod(const std::string& name, const std::string& field = "method");

inline constexpr int kMinSeedsFundamental = 8;  // F: 7 dof, linear 8-point algorithm
inline constexpr int kMinSeedsResection = 6;    // 3x4 camera: 11 dof, 2 equations per seed
inline constexpr int kMinSeedsHomography = 4;   // 8 dof
inline constexpr int kBasisSize = 4;            // projection basis: 4 non-coplanar points

struct TransferOptions {
  TransferMethod method = TransferMethod::kAllSeeds;
  std::vector<int> sources;  // empty: the document's "sources", else automatic
  int max_auto_sources = 4;
  bool refine = true;  // all-seeds: false stops after the DLT resection (the classic baseline)
  int max_bases = 4;   // paper: bases kept per pair (each gives an estimate per direction)
  int max_basis_tests = 2000;   // paper: validity tests per pair (the search bound, ~2 us each)
  int basis_pool = 20;          // paper: seeds in the stratified candidate pool per pair
  double outlier_sigmas = 5.0;  // seeds and estimates beyond this many sigma are rejected
  double min_sigma_px = 0.05;   // floor of noise scales in thresholds (exact data)
};

// Geometry between the novel view and one used source view.
struct SourceLink {
  int view = -1;
  int shared_seeds = 0;
  Eigen::Matrix3d F_novel_from_src = Eigen::Matrix3d::Zero();  // x_novel^T F x_src = 0, px, unit
  Eigen::Vector3d epipole_in_src = Eigen::Vector3d::Zero();  // image of the novel centre (F e = 0)
  Eigen::Vector3d epipole_in_novel = Eigen::Vector3d::Zero();  // image of the source centre
  double rms_epipolar_px = 0.0;  // seeds' RMS distance to their epipolar lines (both images)
  // A view that is only in degenerate pairs (planar scene, pure rotation) has no F with the novel
  // view; its homography to the novel view, fitted to its seeds, maps all of it (px).
  std::optional<Eigen::Matrix3d> H_novel_from_src;
};

// What one ordered (src -> other) direction of the paper's method needs for a basis: the four
// plane homographies of eq. (2) in normalized coordinates (x_norm = T x_pix of each view).
struct PaperBasisState {
  std::array<PointId, 4> ids{};  // A, B, C, D: facets ABC and ACD
  double score_px = 0.0;         // mean epipolar distance of the four points across the views
  double sigma_px[2] = {0, 0};   // held-out-seed RMS transfer error, direction a->b and b->a
  // [direction][facet]: homographies other_from_src and novel_from_src (normalized coordinates).
  Eigen::Matrix3d H_other_from_src[2][2];
  Eigen::Matrix3d H_novel_from_src[2][2];
};

// One used source pair.
struct PairLink {
  int view_a = -1;
  int view_b = -1;
  int seeds = 0;                        // seeds shared by both views (and pair inliers)
  std::string model;                    // "reconstruction", "paper-basis", "epipolar", "homography"
  std::vector<PointId> rejected_seeds;  // seeds dropped as outliers
  double rms_px = 0.0;  // seeds' RMS residual in the novel view under the fitted model
  int iterations = 0;   // all-seeds: refinement iterations
  // all-seeds: the novel camera in the pair's frame (x_novel_pix ~ P_novel X, X as in
  // PairGeometry::X), and its covariance (12x12 over the row-major entries, px^2 included).
  Matrix34d P_novel = Matrix34d::Zero();
  Eigen::Matrix<double, 12, 12> P_novel_covariance = Eigen::Matrix<double, 12, 12>::Zero();
  // paper: the bases in use, best first.
  std::vector<PaperBasisState> bases;
  int bases_tested = 0;
  // homography model: novel_from_a and novel_from_b (px), where fitted (a view needs 4 seeds).
  Eigen::Matrix3d H_novel_from_a = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d H_novel_from_b = Eigen::Matrix3d::Identity();
  std::array<bool, 2> homography_fitted = {false, false};
};

struct Candidate {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  // novel px
  double sigma = 0.0;                           // px per axis
  int pair = -1;                                // index into TransferResult::pairs
  int direction = 0;                            // paper: 0 = from view_a, 1 = from view_b
  int basis = 0;                                // paper: index into PairLink::bases
  bool kept = false;                            // survived the outlier test
};

struct TransferredPoint {
  PointId id = 0;
  bool valid = false;  // false: no estimate (outlier in every pair, or a degenerate ray)
  Eigen::Vector2d x = Eigen::Vector2d::Zero();    // novel px (when valid)
  Eigen::Vector3d x_h = Eigen::Vector3d::Zero();  // homogeneous, unit norm (valid even at infinity)
  double sigma = 0.0;                             // px per axis: sqrt(trace(covariance) / 2)
  int estimates_kept = 0;
  bool seed = false;  // the point is one of the seeds
  // Why the point has no position (valid == false): the pair geometry calls it an outlier in
  // every used pair that shares it (the distance to its epipolar line against the pair's
  // threshold: a mismatch, a T-junction's peer), or no used pair could place it.
  std::string reason;
  // Every estimate; the kept ones, in angular order about x, form the uncertainty polygon (Fig. 8).
  std::vector<Candidate> candidates;
};

struct TransferResult {
  TransferMethod method = TransferMethod::kAllSeeds;
  int width = 0;
  int height = 0;
  std::vector<int> views;           // used source views, ascending
  std::vector<SourceLink> sources;  // one per used view, same order
  std::vector<PairLink> pairs;
  std::vector<TransferredPoint> points;  // every point seen in >= 2 used views, ascending id
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> timing_ms;  // per stage, "total" last
  Eigen::Matrix3d T_novel = Eigen::Matrix3d::Identity();  // normalization of the novel view (seeds)

  const TransferredPoint* Find(PointId id) const;
  const SourceLink* Source(int view) const;
};

// Runs the transfer. Throws GeometryError (with a field) for every refusal: too few seeds for the
// method (the message says how many and why), a named source sharing too few seeds, seeds
// (nearly) coplanar or collinear, no valid projection basis, no usable source pair; InputError for
// sources that are not views. `scene` and `geometry` must belong together.
TransferResult Transfer(const Scene& scene, const SceneGeometry& geometry,
                        const SeedsDocument& seeds, const TransferOptions& options = {});

// Transfers one correspondence (x_src in view `src`, x_other in view `other`, px) with the
// geometry of `result` (the pair must be one of result.pairs): triangulated and projected with the
// novel camera (all-seeds), by projective depth with the best basis (paper), or by epipolar
// intersection. nullopt when the pair is not in use or the ray is degenerate.
std::optional<TransferredPoint> TransferCorrespondence(const TransferResult& result,
                                                       const SceneGeometry& geometry, int src,
                                                       const Eigen::Vector2d& x_src, int other,
                                                       const Eigen::Vector2d& x_other);

// Points of one plane in the projective reconstruction of the pair (src, other): x_src[i] in
// view `src` and its image other_from_src * x_src[i] in `other` (the plane's homography between
// them, e.g. aligned on its pixels), triangulated linearly. Independent of any request (the
// pair's cameras are the scene's), so a mesh computes them once; a zero vector where the pair has
// no reconstruction or the point is degenerate.
std::vector<Eigen::Vector4d> TriangulateOnPlane(const SceneGeometry& geometry, int src, int other,
                                                const Eigen::Matrix3d& other_from_src,
                                                const std::vector<Eigen::Vector2d>& x_src);

// Those points (TriangulateOnPlane) projected by the novel camera of `result`'s pair (src, other):
// all-seeds method ("reconstruction" model) only; nullopt entries otherwise or where degenerate.
// No covariance and no per-point bundle: a plane's fill needs four or more such points, and
// TransferCorrespondence costs a small bundle each.
std::vector<std::optional<Eigen::Vector2d>> TransferOnPlane(const TransferResult& result,
                                                            const SceneGeometry& geometry, int src,
                                                            int other,
                                                            const std::vector<Eigen::Vector4d>& X);

// Parse + validate + Transfer + report: the server's and CLI's entry point. `options.method` and
// `options.sources` are overridden by the document's "method" / "sources" when present. Adds
// "parse" and "report" stages to timing_ms.
nlohmann::json RunTransferRequest(const Scene& scene, const SceneGeometry& geometry,
                                  const nlohmann::json& body, TransferOptions options = {},
                                  const std::string& source = "request body");

}  // namespace sv
