// Shared by the GL tests: backends as test parameters, a share group per test that skips the
// test with the reason when a backend is absent, and small plan builders.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/plan/render_plan.h"
#include "core/render/gl_context.h"

namespace sv::render::testing {

// Whether the default backend gives a context here (tests that need GL skip otherwise).
inline bool GlAvailable() {
  try {
    GlShareGroup::Create();
    return true;
  } catch (const GlUnavailableError&) {
    return false;
  }
}

// Names for INSTANTIATE_TEST_SUITE_P.
inline std::string BackendParamName(const ::testing::TestParamInfo<GlBackend>& info) {
  return GlBackendName(info.param);
}

// Fixture for tests run once per backend (EGL, OSMesa). SetUp creates `group` and a worker
// `context` (current), or skips with the backend's reason when it cannot.
class GlBackendTest : public ::testing::TestWithParam<GlBackend> {
 protected:
  void SetUp() override {
    try {
      GlContextOptions options;
      options.backend = GetParam();
      group = GlShareGroup::Create(options);
      context = group->CreateContext();
    } catch (const GlUnavailableError& e) {
      GTEST_SKIP() << "GL backend " << GlBackendName(GetParam()) << " unavailable: " << e.what();
    }
  }
  std::shared_ptr<GlShareGroup> group;
  std::unique_ptr<GlContext> context;
};

// A triangle of a plan whose source pixels are src_from_dst applied to the destination vertices.
inline PlanTriangle MakeTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                 const Eigen::Vector2d& c, const Eigen::Matrix3d& src_from_dst,
                                 float quality = 1.0f) {
  PlanTriangle t;
  t.dst = {a, b, c};
  for (int i = 0; i < 3; ++i)
    t.src[i] = (src_from_dst * t.dst[i].homogeneous()).hnormalized();
  t.src_from_dst = src_from_dst;
  t.quality = quality;
  return t;
}

// Two triangles covering the axis-aligned rectangle [x0, x1] x [y0, y1] (novel pixels).
inline void AddRect(SourcePlan* source, double x0, double y0, double x1, double y1,
                    const Eigen::Matrix3d& src_from_dst, float quality = 1.0f) {
  const Eigen::Vector2d tl(x0, y0), tr(x1, y0), br(x1, y1), bl(x0, y1);
  source->triangles.push_back(MakeTriangle(tl, tr, br, src_from_dst, quality));
  source->triangles.push_back(MakeTriangle(tl, br, bl, src_from_dst, quality));
}

// The whole image of a width x height target: [-0.5, w - 0.5] x [-0.5, h - 0.5].
inline void AddFullFrame(SourcePlan* source, int width, int height,
                         const Eigen::Matrix3d& src_from_dst, float quality = 1.0f) {
  AddRect(source, -0.5, -0.5, width - 0.5, height - 0.5, src_from_dst, quality);
}

inline cv::Vec4b Px(const cv::Mat& bgra, int x, int y) {
  return bgra.at<cv::Vec4b>(y, x);
}

}  // namespace sv::render::testing
