// Disocclusion fill (goes beyond the paper; the standard last step of depth-image-based rendering,
// e.g. Fehn 2004, Zinger et al. 2010): where the novel view sees past an occluder at something no
// source shows - or where the only source triangle there was distrusted and left out - the render
// has a hole. What is seen through such a hole is, nearly always, the background beside it: so each
// hole pixel takes the colour of the FARTHEST of the nearest fully covered pixels to its left,
// right, above and below (depth keys from the renderer; without them, the nearest one). Only holes
// are filled: uncovered pixels inside the convex hull of what the render covers, within
// `max_gap_px` of a covered pixel along a row or column; the outside stays transparent, so an
// image never claims more of the view than its sources cover.
#pragma once

#include <opencv2/core.hpp>

namespace sv::render {

struct HoleFillOptions {
  int max_gap_px =
      96;  // A pixel farther than this from covered pixels (row and column) stays a hole.
};

// `bgra`: CV_8UC4, straight alpha (0 = uncovered, partial at antialiased edges; partial pixels
// get the fill colour underneath them). `depth`: CV_32F of the same size, larger = farther (the
// renderer's depth keys), or empty. Returns the number of pixels filled (partial ones included).
int FillHoles(cv::Mat& bgra, const cv::Mat& depth, const HoleFillOptions& options = {});

}  // namespace sv::render
