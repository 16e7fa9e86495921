// Several render workers, each with its own context on its own thread, sampling scene textures
// uploaded once into their share group (the server's arrangement, issue 6).
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "core/render/gl_objects.h"
#include "core/render/renderer.h"
#include "core/render/scene_textures.h"
#include "core/util/error.h"
#include "tests/render/gl_test_util.h"

namespace sv::render {
namespace {

using testing::AddFullFrame;
using testing::AddRect;
using ThreadsTest = testing::GlBackendTest;

cv::Mat Gradient(int w, int h, int phase) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((x * 3 + phase) % 256),
                                        static_cast<uchar>((y * 5 + phase) % 256),
                                        static_cast<uchar>((x + y + phase) % 256));
  return m;
}

TEST_P(ThreadsTest, TwoWorkersShareSceneTexturesAndRenderIdentically) {
  // Uploaded from the test thread through the resource context, before any worker exists.
  context.reset();
  auto textures = SceneTextures::Upload(group, {Gradient(96, 64, 0), Gradient(96, 64, 77)});
  RenderPlan plan;
  plan.width = 80;
  plan.height = 60;
  plan.sources = {{0, {}}, {1, {}}};
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(2, 0) = 0.002;  // Mild perspective.
  AddFullFrame(&plan.sources[0], 80, 60, h, 1.0f);
  AddRect(&plan.sources[1], 20.5, 10.5, 70.5, 50.5, Eigen::Matrix3d::Identity(), 2.0f);

  cv::Mat reference;
  {
    std::unique_ptr<GlContext> c = group->CreateContext();
    Renderer r(*c);
    reference = r.Render(plan, *textures).bgra.clone();
  }
  ASSERT_GT(cv::countNonZero(reference.reshape(1)), 0);

  constexpr int kThreads = 2, kRenders = 15;
  std::atomic<int> mismatches{0}, failures{0};
  std::vector<std::string> errors(kThreads);
  std::vector<std::thread> workers;
  for (int t = 0; t < kThreads; ++t) {
    workers.emplace_back([&, t] {
      try {
        std::unique_ptr<GlContext> c = group->CreateContext();
        Renderer renderer(*c);
        for (int i = 0; i < kRenders; ++i) {
          const cv::Mat out = renderer.Render(plan, *textures).bgra;
          cv::Mat diff;
          cv::absdiff(out, reference, diff);
          if (cv::countNonZero(diff.reshape(1)) != 0) ++mismatches;
        }
        CheckGlError("worker");
      } catch (const std::exception& e) {
        errors[static_cast<size_t>(t)] = e.what();
        ++failures;
      }
    });
  }
  for (std::thread& w : workers)
    w.join();
  for (const std::string& e : errors)
    EXPECT_EQ(e, "");
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);

  // Released from a thread that has no context current: the destructor uses the resource context.
  ASSERT_EQ(CurrentGlContext(), nullptr);
  textures.reset();
  EXPECT_EQ(LeakedGlObjects(), 0);
}

// A scene can also be loaded and dropped while workers are rendering other scenes.
TEST_P(ThreadsTest, UploadsFromAnotherThreadWhileAWorkerRenders) {
  context.reset();
  auto first = SceneTextures::Upload(group, {Gradient(64, 48, 5)});
  RenderPlan plan;
  plan.width = 64;
  plan.height = 48;
  plan.sources = {{0, {}}};
  AddFullFrame(&plan.sources[0], 64, 48, Eigen::Matrix3d::Identity());
  std::atomic<bool> stop{false};
  std::atomic<int> bad{0}, renders{0};
  std::string error;
  std::thread worker([&] {
    try {
      std::unique_ptr<GlContext> c = group->CreateContext();
      Renderer renderer(*c);
      const cv::Mat ref = renderer.Render(plan, *first).bgra.clone();
      while (!stop || renders < 5) {
        cv::Mat diff;
        cv::absdiff(renderer.Render(plan, *first).bgra, ref, diff);
        if (cv::countNonZero(diff.reshape(1)) != 0) ++bad;
        ++renders;
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  for (int i = 0; i < 5; ++i) {
    auto other = SceneTextures::Upload(group, {Gradient(128, 96, i)});
    EXPECT_EQ(other->size(), 1u);
  }
  stop = true;
  worker.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GE(renders.load(), 5);
  EXPECT_EQ(LeakedGlObjects(), 0);
}

// Textures uploaded on first use (a large scene's): the first render that samples a view uploads
// it, from a worker's thread, once even when two workers ask at once; the pixels are those of the
// textures uploaded at load; a view nobody draws is never uploaded; a bad image fails at once.
TEST_P(ThreadsTest, TexturesUploadedOnFirstUseRenderAsThoseUploadedAtLoad) {
  context.reset();
  Scene scene;
  for (int phase : {0, 77, 150}) {
    SceneView v;
    v.pixels = Gradient(96, 64, phase);
    v.width = 96;
    v.height = 64;
    scene.views.push_back(v);
  }
  const auto eager = SceneTextures::Upload(group, scene);
  const auto lazy = SceneTextures::OnFirstUse(group, scene);
  EXPECT_EQ(lazy->size(), 3u);
  EXPECT_EQ(lazy->uploaded(), 0);
  EXPECT_EQ(lazy->gl_bytes(), 0u);
  RenderPlan plan;
  plan.width = 80;
  plan.height = 60;
  plan.sources = {{0, {}}, {2, {}}};
  AddFullFrame(&plan.sources[0], 80, 60, Eigen::Matrix3d::Identity(), 1.0f);
  AddRect(&plan.sources[1], 20.5, 10.5, 70.5, 50.5, Eigen::Matrix3d::Identity(), 2.0f);
  cv::Mat reference;
  {
    std::unique_ptr<GlContext> c = group->CreateContext();
    Renderer r(*c);
    reference = r.Render(plan, *eager).bgra.clone();
  }
  std::atomic<int> mismatches{0};
  std::vector<std::string> errors(2);
  std::vector<std::thread> workers;
  for (int t = 0; t < 2; ++t)
    workers.emplace_back([&, t] {
      try {
        std::unique_ptr<GlContext> c = group->CreateContext();
        Renderer renderer(*c);
        for (int i = 0; i < 3; ++i) {
          cv::Mat diff;
          cv::absdiff(renderer.Render(plan, *lazy).bgra, reference, diff);
          if (cv::countNonZero(diff.reshape(1)) != 0) ++mismatches;
        }
      } catch (const std::exception& e) {
        errors[size_t(t)] = e.what();
      }
    });
  for (std::thread& w : workers)
    w.join();
  for (const std::string& e : errors)
    EXPECT_EQ(e, "");
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(lazy->uploaded(), 2);  // View 1 is drawn by no plan.
  EXPECT_EQ(lazy->gl_bytes(), eager->view(0).gl_bytes + eager->view(2).gl_bytes);

  Scene bad = scene;
  bad.views[1].pixels = cv::Mat(64, 96, CV_16UC3, cv::Scalar::all(0));
  try {
    (void)SceneTextures::OnFirstUse(group, bad);
    FAIL() << "accepted a 16-bit image";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("source image 1"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, ThreadsTest,
                         ::testing::Values(GlBackend::kEgl, GlBackend::kOsmesa),
                         testing::BackendParamName);

}  // namespace
}  // namespace sv::render
