// GET /metrics of a running replica, after renders, through promtool (Prometheus's own linter of
// the text exposition format): what Prometheus and prometheus-adapter will scrape. It must also
// carry the pods metric the HorizontalPodAutoscaler scales on (deploy/k8s/base/hpa.yaml).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>

#include "tests/server/process_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

TEST(Metrics, AScrapePassesPromtoolAndCarriesTheAutoscalingMetric) {
  const CommandResult which = RunCommand({"/bin/sh", "-c", "command -v promtool"});
  ASSERT_EQ(which.exit_code, 0) << "promtool is not installed (deploy/install-deps.sh installs "
                                   "Debian's prometheus package, which has it)";
  TempDir home;
  ServerProcess server(home / "data");
  server.WaitLoaded(60.0);
  // Every kind of sample: requests of several routes and statuses, render stage histograms.
  const HttpResult seeds = server.Get("/v1/scenes/demo/views/0/seeds");
  ASSERT_EQ(seeds.status, 200);
  ASSERT_EQ(server.Post("/v1/scenes/demo/render", seeds.body).status, 200) << server.Log();
  ASSERT_EQ(server.Get("/v1/scenes/missing").status, 404);
  // The render's worker counts as busy until its job returns, which can be just after the client
  // has the answer (seen once under load in CI): the gauge settles at 0 within moments.
  HttpResult metrics = server.Get("/metrics");
  for (int i = 0; i < 50 && metrics.status == 200 &&
                  metrics.body.find("\nsparseview_renders_in_flight 0\n") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    metrics = server.Get("/metrics");
  }
  ASSERT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find("\nsparseview_renders_in_flight 0\n"), std::string::npos)
      << metrics.body;
  EXPECT_NE(metrics.body.find("# TYPE sparseview_renders_in_flight gauge\n"), std::string::npos);
  EXPECT_NE(metrics.body.find("sparseview_render_stage_seconds_bucket{stage=\"draw\""),
            std::string::npos);
  const std::filesystem::path scrape = home / "metrics.txt";
  std::ofstream(scrape) << metrics.body;
  const CommandResult check =
      RunCommand({"/bin/sh", "-c", "promtool check metrics < '" + scrape.string() + "' 2>&1"});
  EXPECT_EQ(check.exit_code, 0) << check.out;
  EXPECT_EQ(check.out, "") << "promtool found problems:\n" << check.out;
  // The control: promtool does flag a malformed exposition.
  std::ofstream(home / "bad.txt") << "# TYPE broken counter\nbroken{a=\"1\" 2\n";
  EXPECT_NE(RunCommand({"/bin/sh", "-c",
                        "promtool check metrics < '" + (home / "bad.txt").string() + "' 2>&1"})
                .exit_code,
            0);
}

}  // namespace
}  // namespace sv::testing
