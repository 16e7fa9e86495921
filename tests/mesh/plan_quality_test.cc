// The plan builder's per-triangle choices: the warp quality used between sources, and when the
// affine map of the corners replaces the eq. (2) homography (noise amplified by a side nearly on
// an epipolar line).
#include <gtest/gtest.h>

#include "core/mesh/plan_builder.h"

namespace sv::mesh {
namespace {

// A triangle whose source is the novel view under a perspective homography.
PlanTriangle Perspective(const std::array<Eigen::Vector2d, 3>& dst) {
  PlanTriangle t;
  t.dst = dst;
  t.src_from_dst << 1.0, 0.1, 5.0, 0.05, 1.1, -3.0, 4e-4, 2e-4, 1.0;
  for (int k = 0; k < 3; ++k)
    t.src[k] = (t.src_from_dst * t.dst[k].homogeneous()).hnormalized();
  return t;
}

TEST(PlanChoices, ExactCornersKeepTheProjectiveMap) {
  const PlanTriangle t =
      Perspective({Eigen::Vector2d(0, 0), Eigen::Vector2d(300, 20), Eigen::Vector2d(40, 250)});
  const Eigen::Vector3d epipole(1.0, 0.0, 0.0);  // At infinity, horizontal epipolar lines.
  EXPECT_FALSE(AffineSuffices(t, epipole, 0.0));
  // The affine map agrees at the corners.
  const Eigen::Matrix3d A = AffineSrcFromDst(t);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(((A * t.dst[k].homogeneous()).hnormalized() - t.src[k]).norm(), 0.0, 1e-9);
}

TEST(PlanChoices, ASideOnAnEpipolarLineMakesNoiseWin) {
  // The side from corner 0 to corner 1 is horizontal, like the epipolar lines: eq. (2) is nearly
  // degenerate and half a pixel of corner noise outweighs the perspective.
  const PlanTriangle t =
      Perspective({Eigen::Vector2d(0, 0), Eigen::Vector2d(60, 0.05), Eigen::Vector2d(10, 40)});
  const Eigen::Vector3d epipole(1.0, 0.0, 0.0);
  EXPECT_TRUE(AffineSuffices(t, epipole, 0.5));
  // The same triangle with the epipole straight above (vertical epipolar lines): well
  // conditioned, but small; half a pixel of noise still outweighs its small perspective.
  EXPECT_TRUE(AffineSuffices(t, Eigen::Vector3d(0.0, 1.0, 0.0), 0.5));
  // A large triangle under strong perspective with well-conditioned sides keeps the homography.
  const PlanTriangle big =
      Perspective({Eigen::Vector2d(0, 0), Eigen::Vector2d(700, 300), Eigen::Vector2d(100, 600)});
  EXPECT_FALSE(AffineSuffices(big, Eigen::Vector3d(0.0, 1.0, 0.0), 0.5));
}

TEST(PlanChoices, QualityPrefersUndistortedAndFineSampling) {
  PlanTriangle same;
  same.dst = {Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 0), Eigen::Vector2d(0, 10)};
  same.src = same.dst;
  same.src_from_dst.setIdentity();
  EXPECT_NEAR(TriangleQuality(same, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(TriangleQuality(same, 1.0), 0.5, 1e-12);  // 1 / (1 + sigma)
  PlanTriangle squashed = same;
  squashed.src_from_dst = Eigen::Vector3d(2.0, 0.5, 1.0).asDiagonal();
  EXPECT_NEAR(TriangleQuality(squashed, 0.0), 0.25 * 0.5, 1e-12);  // anisotropy * resolution
}

}  // namespace
}  // namespace sv::mesh
