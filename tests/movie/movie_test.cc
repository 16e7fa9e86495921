// Movies: the MP4 writer against FFmpeg's own decoder (frame count, size, codec, the index before
// the data), its refusals (odd sizes, a writer that never finished leaves no file), the size
// limit, and a three-keyframe fly-by of Merton College made by `sparseview movie` that decodes
// with the expected frame count and size and plays to the end in Debian's Chromium (headless,
// driven by playwright-core: tests/js/play_movie.mjs).
#include "core/movie/movie.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/movie/mp4.h"
#include "core/util/error.h"
#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::movie {
namespace {

using ::sv::testing::TempDir;

cv::Mat Frame(int w, int h, int k) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec3b>(y, x) =
          cv::Vec3b(uchar((x * 4 + k * 9) & 255), uchar((y * 4) & 255), uchar((k * 17) & 255));
  return m;
}

TEST(Mp4, WritesWhatTheDecoderReadsBack) {
  TempDir dir;
  const auto path = dir / "a.mp4";
  {
    Mp4Options o;
    o.fps = 12;
    Mp4Writer w(path, 96, 64, o);
    for (int k = 0; k < 30; ++k)
      w.Write(Frame(96, 64, k));
    w.Finish();
    EXPECT_EQ(w.frames(), 30);
  }
  const VideoInfo info = ProbeVideo(path);
  EXPECT_EQ(info.codec, "h264");
  EXPECT_EQ(info.pixel_format, "yuv420p");
  EXPECT_EQ(info.width, 96);
  EXPECT_EQ(info.height, 64);
  EXPECT_EQ(info.frames, 30);
  EXPECT_NEAR(info.fps, 12.0, 1e-9);
  EXPECT_NEAR(info.duration_s, 2.5, 0.1);
  EXPECT_TRUE(info.faststart);
}

TEST(Mp4, RefusesOddSizesAndLeavesNoPartialFile) {
  TempDir dir;
  EXPECT_THROW(Mp4Writer(dir / "odd.mp4", 95, 64, {}), InputError);
  {
    Mp4Writer w(dir / "partial.mp4", 64, 64, {});
    w.Write(Frame(64, 64, 0));
  }  // Destroyed without Finish.
  EXPECT_FALSE(std::filesystem::exists(dir / "partial.mp4"));
}

TEST(Movie, SizeLimitIsChecked) {
  const nlohmann::json doc = nlohmann::json::parse(R"({
    "width": 1920, "height": 1080, "fps": 30,
    "keyframes": [{"time": 0, "view": {"between": [0, 1], "t": 0}},
                  {"time": 10, "view": {"between": [0, 1], "t": 1}}]})");
  const MovieRequest r = ParseMovieRequest(doc, "body", 3);
  EXPECT_EQ(views::FrameCount(r.path), 301);
  try {
    CheckMovieLimits(r, 1920, 1080, {});
    FAIL() << "a 624-megapixel movie was accepted";
  } catch (const MovieTooLarge& e) {
    EXPECT_NE(std::string(e.what()).find("400 megapixels"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CheckMovieLimits(r, 640, 360, {}));
  nlohmann::json bad = doc;
  bad["crf"] = 60;
  EXPECT_THROW(ParseMovieRequest(bad, "body", 3), InputError);
  bad = doc;
  bad["frame_rate"] = 30;
  try {
    ParseMovieRequest(bad, "body", 3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "frame_rate");
  }
}

TEST(Movie, MertonThreeKeyframesDecodeAndPlayInChromium) {
  SV_REQUIRE_REAL_DATA(data, "merton_college");
  TempDir dir;
  const auto scene = dir / "merton";
  auto r = ::sv::testing::RunCli({"import", "vgg", data.string(), "--out", scene.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // View 0, a blend of the three, view 2: 2 s at 12 fps = 25 frames.
  const nlohmann::json path = nlohmann::json::parse(R"({
    "width": 384, "height": 288, "fps": 12,
    "keyframes": [
      {"time": 0, "view": {"between": [0, 1], "t": 0, "method": "rectified"}},
      {"time": 1, "view": {"between": [0, 1], "t": 1, "method": "rectified"}},
      {"time": 2, "view": {"orbit": {"from": 1, "azimuth_deg": 8}}}]})");
  { std::ofstream(dir / "path.json") << path.dump(); }
  const auto movie = dir / "fly.mp4";
  r = ::sv::testing::RunCli({"movie", scene.string(), "--path", (dir / "path.json").string(),
                             "--out", movie.string(), "--report", (dir / "report.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("25/25 frames"), std::string::npos) << r.err;  // The progress bar.
  const VideoInfo info = ProbeVideo(movie);
  EXPECT_EQ(info.frames, 25);
  EXPECT_EQ(info.width, 384);
  EXPECT_EQ(info.height, 288);
  EXPECT_EQ(info.codec, "h264");
  EXPECT_TRUE(info.faststart);
  std::printf("%s\n", r.out.c_str());

  // Chromium plays it to the end at its size.
  const auto played = ::sv::testing::RunCommand(
      {"node", (::sv::testing::ProtoDir() / ".." / "tests" / "js" / "play_movie.mjs").string(),
       movie.string()});
  ASSERT_EQ(played.exit_code, 0) << played.out
                                 << "\n(deploy/install-deps.sh installs chromium and the npm "
                                    "packages: npm ci)";
  const std::string line = played.out.substr(0, played.out.find('\n'));
  const auto seen = nlohmann::json::parse(line);
  std::printf("chromium: %s\n", line.c_str());
  EXPECT_EQ(seen["canPlay"], "probably");
  EXPECT_EQ(seen["width"], 384);
  EXPECT_EQ(seen["height"], 288);
  EXPECT_TRUE(seen["ended"].get<bool>());
  EXPECT_NEAR(seen["duration"].get<double>(), 25.0 / 12.0, 0.1);
  EXPECT_GE(seen["decoded"].get<int>(), 24);
}

}  // namespace
}  // namespace sv::movie
