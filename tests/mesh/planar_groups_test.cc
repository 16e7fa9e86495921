// The plane homography fit of planar groups (planar_groups.h, FitHomography): exact on exact
// points, with both minimal (4 points: an 8 x 9 system) and over-determined sets, refused for
// collinear points, and signed so that the points map with a positive third coordinate - the
// renderer's sampling density and the decals' "in front" test read that sign.
#include "core/mesh/planar_groups.h"

#include <gtest/gtest.h>

#include <random>

namespace sv::mesh {
namespace {

TEST(FitHomography, ExactPositiveAndRefusesCollinearPoints) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 700.0), d(-0.2, 0.2), p(-4e-4, 4e-4);
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Matrix3d H;
    H << 1.0 + d(rng), d(rng), 50.0 * d(rng), d(rng), 1.0 + d(rng), 50.0 * d(rng), p(rng), p(rng),
        1.0;
    for (const size_t n : {size_t(4), size_t(30)}) {
      std::vector<Eigen::Vector2d> a, b;
      for (size_t i = 0; i < n; ++i) {
        a.emplace_back(u(rng), u(rng));
        b.push_back((H * a.back().homogeneous()).hnormalized());
      }
      const auto fit = FitHomography(a, b);
      ASSERT_TRUE(fit.has_value()) << "trial " << trial << ", " << n << " points";
      EXPECT_LT(fit->max_residual_px, 1e-6);
      for (const auto& x : a)
        EXPECT_GT((fit->dst_from_src * x.homogeneous()).z(), 0.0) << "trial " << trial;
      EXPECT_LT((fit->dst_from_src / fit->dst_from_src(2, 2) - H).norm(), 1e-6);
    }
  }
  const std::vector<Eigen::Vector2d> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  EXPECT_FALSE(FitHomography(line, line).has_value());
}

}  // namespace
}  // namespace sv::mesh
