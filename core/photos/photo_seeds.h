// Seeds from a real photograph that is not in the scene (issue 15; the paper's third way to
// specify a novel view, section 6: "seed points ... picked from a real view", done without the
// operator): the photo's SIFT keypoints are matched to each source view and verified by a
// fundamental matrix (features.h); the photo's corners are matched to the source's scene points
// along the epipolar lines of that F (corner_matching.h, two passes); a scene point becomes a
// seed at the photo corner it matched when every source that sees it and has a verified geometry
// with the photo agrees (the same corner from each, and the point on its epipolar line in the
// photo from each). The render of that seeds document shows the scene from the photo's viewpoint.
//
// A photo that does not show the scene is refused (GeometryError) with what was found per
// source: too few SIFT matches consistent with one F, a planar pair (a homography explains the
// matches: no parallax to place points off that plane), or too few verified seeds.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/photos/corner_matching.h"
#include "core/photos/corners.h"
#include "core/photos/features.h"
#include "core/scene/scene.h"

namespace sv::photos {

struct PhotoSeedsOptions {
  FeatureOptions features;
  PairGeometryOptions pair{.f_threshold_px = 2.0, .min_inliers = 40};
  // Of the mutual matches at least this share consistent with F (an unrelated photo's chance
  // matches rarely are).
  double min_inlier_ratio = 0.25;
  CornerOptions corners;
  CornerMatchOptions matching;
  double track_sigmas = 3.0;
  double min_threshold_px = 1.0;
  double agree_px = 1.5;  // Two sources' photo corners for one point: the same corner.
  int min_seeds = 12;
};

struct SourceMatchReport {
  int view = -1;
  int matches = 0, inliers = 0;
  double rms_px = 0.0;
  bool planar = false;
  bool verified = false;  // F verified and corners matched.
  int corner_matches = 0;
  double corner_rms_px = 0.0;
  std::string note;
};

struct PhotoSeedsReport {
  int width = 0, height = 0;
  int keypoints = 0, corners = 0;
  std::vector<SourceMatchReport> sources;
  int candidates = 0;     // Scene points matched from some source.
  int disagree = 0;       // Two sources matched them to different corners.
  int off_epipolar = 0;   // Off the epipolar line of another source.
  int single_source = 0;  // Seen by fewer than two of the sources (cannot be transferred).
  int seeds = 0;
  double ms = 0.0;
  nlohmann::json ToJson() const;
};

struct PhotoSeeds {
  // {"width", "height", "seeds": [{"id", "x", "y"}], "sources": [...], "report": report}: the
  // report under "report", which /transfer and /render ignore (as beside a view's seeds), so
  // the document is posted there as it is.
  nlohmann::json document;
  PhotoSeedsReport report;
};

// `scene` with decoded pixels; `photo_bgr` upright (photo_io.h); `sources`: view indices (empty:
// every view). InputError for bad sources, GeometryError when the photo does not show the scene.
PhotoSeeds SeedsFromPhoto(const Scene& scene, const cv::Mat& photo_bgr, std::vector<int> sources,
                          const PhotoSeedsOptions& options = {});

}  // namespace sv::photos
