// The browser viewer (GET /) in a real browser: headless Chromium loads the page from a running
// `sparseview serve` with its demo scene, runs the page's script (scene list, then view 0 rendered
// from the others through POST /render) and the resulting DOM is checked: the browser decoded the
// rendered image at the seeds document's size, and shows the Server-Timing stages and the plan's
// triangle counts it read from the response headers (CORS-exposed).
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <string>

#include "tests/server/process_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

// SPARSEVIEW_BROWSER, else chromium on PATH (deploy/install-deps.sh installs it).
std::string Browser() {
  if (const char* b = std::getenv("SPARSEVIEW_BROWSER"); b && *b) return b;
  const CommandResult which = RunCommand({"/bin/sh", "-c", "command -v chromium"});
  std::string path = which.out;
  while (!path.empty() && (path.back() == '\n' || path.back() == ' '))
    path.pop_back();
  return path;
}

TEST(ViewerBrowser, RendersTheDemoSceneInChromium) {
  const std::string browser = Browser();
  ASSERT_FALSE(browser.empty())
      << "no browser: install chromium (deploy/install-deps.sh) or set SPARSEVIEW_BROWSER";
  TempDir home;
  ServerProcess server(home / "data");
  server.WaitLoaded(60.0);
  TempDir profile;
  const CommandResult r =
      RunCommand({browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--user-data-dir=" + profile.path().string(), "--virtual-time-budget=20000",
                  "--dump-dom", "http://127.0.0.1:" + std::to_string(server.port()) + "/"});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string& dom = r.out;
  // The scene list and the scene.
  EXPECT_NE(dom.find("<button>demo (3 views"), std::string::npos) << dom;
  // The rendered view, decoded by the browser at the novel view's size.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      dom, m, std::regex(R"(view 0 rendered from views ([0-9, ]+) \((\d+) seeds\), (\d+)x(\d+))")))
      << dom << "\n"
      << server.Log();
  EXPECT_GT(std::stoi(m[2]), 20);
  EXPECT_EQ(m[3], "768");
  EXPECT_EQ(m[4], "576");
  // What the page read from the response headers.
  EXPECT_TRUE(std::regex_search(dom, std::regex(R"(Server-Timing: .*draw;dur=[0-9.]+)"))) << dom;
  EXPECT_TRUE(std::regex_search(dom, std::regex(R"(Triangles: .*drawn=[1-9][0-9]*)"))) << dom;
  EXPECT_TRUE(std::regex_search(dom, std::regex(R"(sources drawn: [0-9])"))) << dom;
}

}  // namespace
}  // namespace sv::testing
