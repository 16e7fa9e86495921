// The stages of `import photos` one by one, on images whose answer is known: EXIF orientation,
// file order, LSD's pixel convention, corner positions, the corner matcher on a known homography,
// union-find tracks refusing same-view conflicts, and the edge rules (support, crossings,
// T-junction candidates).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/photos/corners.h"
#include "core/photos/edges.h"
#include "core/photos/photo_io.h"
#include "core/photos/tracks.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "tests/testing/testing.h"

namespace sv::photos {
namespace {

namespace fs = std::filesystem;

// A JPEG of `img` with an EXIF APP1 segment carrying orientation `o` (little- or big-endian TIFF).
std::string JpegWithOrientation(const cv::Mat& img, int o, bool big_endian) {
  std::vector<unsigned char> jpg;
  cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 95});
  std::string tiff =
      big_endian ? std::string("MM\0\x2a\0\0\0\x08", 8) : std::string("II\x2a\0\x08\0\0\0", 8);
  auto u16 = [&](unsigned v) {
    if (big_endian) {
      tiff += char(v >> 8);
      tiff += char(v & 0xff);
    } else {
      tiff += char(v & 0xff);
      tiff += char(v >> 8);
    }
  };
  auto u32 = [&](unsigned v) {
    if (big_endian) {
      u16(v >> 16);
      u16(v & 0xffff);
    } else {
      u16(v & 0xffff);
      u16(v >> 16);
    }
  };
  u16(1);       // One entry.
  u16(0x0112);  // Orientation.
  u16(3);       // SHORT.
  u32(1);       // One value.
  u16(unsigned(o));
  u16(0);
  u32(0);  // No next IFD.
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  std::string app1 = "\xFF\xE1";
  const size_t len = payload.size() + 2;
  app1 += char(len >> 8);
  app1 += char(len & 0xff);
  app1 += payload;
  std::string bytes(jpg.begin(), jpg.end());
  return bytes.substr(0, 2) + app1 + bytes.substr(2);
}

// A 40 x 20 image whose top-left 10 x 5 block is white: where it lands says how it was turned.
cv::Mat Marker() {
  cv::Mat img(20, 40, CV_8UC3, cv::Scalar(0, 0, 0));
  img(cv::Rect(0, 0, 10, 5)).setTo(cv::Scalar(255, 255, 255));
  return img;
}

TEST(PhotoIo, ExifOrientationTurnsThePhotoUpright) {
  for (bool be : {false, true}) {
    for (int o = 1; o <= 8; ++o) {
      SCOPED_TRACE("orientation " + std::to_string(o) + (be ? " big-endian" : " little-endian"));
      const std::string bytes = JpegWithOrientation(Marker(), o, be);
      EXPECT_EQ(ExifOrientation(bytes), o);
      const Photo p = DecodePhoto(bytes, "test.jpg");
      const bool turned = o >= 5;
      EXPECT_EQ(p.bgr.cols, turned ? 20 : 40);
      EXPECT_EQ(p.bgr.rows, turned ? 40 : 20);
      // The stored top-left corner lands where the orientation says (EXIF 2.3, table of 0x0112).
      const int w = p.bgr.cols - 1, h = p.bgr.rows - 1;
      const cv::Point expected[9] = {{},     {0, 0}, {w, 0}, {w, h}, {0, h},
                                     {0, 0}, {w, 0}, {w, h}, {0, h}};
      const cv::Vec3b px = p.bgr.at<cv::Vec3b>(expected[o]);
      EXPECT_GT(px[0], 200) << "the marked corner is not at " << expected[o];
    }
  }
  EXPECT_EQ(ExifOrientation("not a jpeg"), 1);
  std::vector<unsigned char> plain;
  cv::imencode(".jpg", Marker(), plain);
  EXPECT_EQ(ExifOrientation(std::string(plain.begin(), plain.end())), 1);
}

TEST(PhotoIo, BadPhotosAreRefusedWithTheirName) {
  std::vector<unsigned char> jpg;
  cv::imencode(".jpg", Marker(), jpg);
  const std::string bytes(jpg.begin(), jpg.end());
  try {
    DecodePhoto(bytes.substr(0, bytes.size() / 2), "cut.jpg");
    FAIL() << "a truncated JPEG was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.jpg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DecodePhoto("GIF89a....", "x.gif"), InputError);
  EXPECT_THROW(DecodePhoto(bytes, "big.jpg", 100), InputError);  // 800 pixels > 100.
}

TEST(PhotoIo, PhotosAreListedInNaturalFileNameOrder) {
  ::sv::testing::TempDir dir;
  for (const char* name : {"IMG_10.jpg", "IMG_2.JPG", "IMG_1.png", "notes.txt", "a.pgm"})
    WriteFileAtomic(dir / name, "x");
  fs::create_directory(dir / "sub.jpg");  // A directory is not a photo.
  std::vector<std::string> names;
  for (const fs::path& p : ListPhotos(dir.path()))
    names.push_back(p.filename().string());
  // Byte order of characters ("I" < "a"), digit runs by value.
  EXPECT_EQ(names, (std::vector<std::string>{"IMG_1.png", "IMG_2.JPG", "IMG_10.jpg", "a.pgm"}));
  EXPECT_THROW(ListPhotos(dir / "missing"), InputError);
}

// A white square on black covering pixels [100, 199] x [60, 159]: its borders lie half way
// between pixel centres, at x = 99.5 and 199.5, y = 59.5 and 159.5 (scene.h convention).
cv::Mat Square() {
  cv::Mat img(240, 320, CV_8U, cv::Scalar(20));
  img(cv::Rect(100, 60, 100, 100)).setTo(cv::Scalar(230));
  cv::GaussianBlur(img, img, cv::Size(5, 5), 0.8);
  return img;
}

TEST(Corners, SegmentsFollowTheScenePixelConvention) {
  const std::vector<Segment> segs = DetectSegments(Square(), 8.0);
  ASSERT_GE(segs.size(), 4u);
  // Each border once, within 0.05 px of where it is (the blur is symmetric, so no bias is left).
  const double borders_x[2] = {99.5, 199.5}, borders_y[2] = {59.5, 159.5};
  int found = 0;
  for (const Segment& s : segs) {
    const Eigen::Vector2d mid = 0.5 * (s.a + s.b);
    for (double x : borders_x)
      if (std::abs(s.a.x() - s.b.x()) < 0.5 && std::abs(mid.x() - x) < 1.0) {
        ++found;
        EXPECT_NEAR(mid.x(), x, 0.05);
      }
    for (double y : borders_y)
      if (std::abs(s.a.y() - s.b.y()) < 0.5 && std::abs(mid.y() - y) < 1.0) {
        ++found;
        EXPECT_NEAR(mid.y(), y, 0.05);
      }
  }
  EXPECT_EQ(found, 4);
}

TEST(Corners, CornersOfASquareAreFoundToSubPixelAccuracy) {
  const ViewCorners c = DetectCorners(Square());
  const Eigen::Vector2d truth[4] = {{99.5, 59.5}, {199.5, 59.5}, {199.5, 159.5}, {99.5, 159.5}};
  for (const Eigen::Vector2d& t : truth) {
    double best = 1e9;
    for (const Eigen::Vector2d& x : c.corners)
      best = std::min(best, (x - t).norm());
    EXPECT_LT(best, 0.3) << "corner " << t.transpose();
  }
}

TEST(Tracks, ALinkJoiningTwoCornersOfOneViewIsRefused) {
  // Three views, one corner each in views 1 and 2, two in view 0: 0a-1, 1-2, 2-0b would make a
  // track with both corners of view 0. The weakest link (2-0b) is refused.
  const std::vector<std::vector<Eigen::Vector2d>> corners = {
      {{10, 10}, {50, 50}}, {{12, 10}}, {{14, 10}}};
  std::vector<PairMatches> m = {
      {0, 1, {{0, 0, 0.99}}}, {1, 2, {{0, 0, 0.98}}}, {0, 2, {{1, 0, 0.80}}}};
  TrackStats stats;
  const std::vector<Track> tracks = BuildTracks({2, 1, 1}, m, corners, {}, &stats);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(stats.links_refused_same_view, 1);
  ASSERT_EQ(tracks[0].observations.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(tracks[0].observations[k].view, int(k));
    EXPECT_EQ(tracks[0].observations[k].corner, 0);
  }
}

TEST(Tracks, AnObservationOffAPairsEpipolarLineIsDropped) {
  // F of a horizontal translation: x_b^T F x_a = 0 means equal y. View 2's corner is 5 px off in
  // y from those of views 0 and 1: both of its pairs call it off, it goes.
  Eigen::Matrix3d F;
  F << 0, 0, 0, 0, 0, -1, 0, 1, 0;
  const std::vector<std::vector<Eigen::Vector2d>> corners = {{{10, 10}}, {{20, 10}}, {{30, 15}}};
  std::vector<PairMatches> m = {{0, 1, {{0, 0, 0.9}}}, {1, 2, {{0, 0, 0.9}}}};
  std::vector<PairModel> models = {{0, 1, true, F, false, {}, 1.0},
                                   {0, 2, true, F, false, {}, 1.0},
                                   {1, 2, true, F, false, {}, 1.0}};
  TrackStats stats;
  const std::vector<Track> tracks = BuildTracks({1, 1, 1}, m, corners, models, &stats);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(stats.observations_dropped, 1);
  ASSERT_EQ(tracks[0].observations.size(), 2u);
  EXPECT_EQ(tracks[0].observations[1].view, 1);
}

TEST(Edges, NeedTwoViewsAndDoNotCross) {
  // Points 0-3 at the corners of a square in both views, 4 and 5 making a diagonal across it.
  const std::vector<ViewPoint> pts = {{0, 0, 0},   {1, 100, 0},  {2, 100, 100},
                                      {3, 0, 100}, {4, -20, 50}, {5, 120, 50}};
  std::vector<Segment> square = {
      {{0, 0}, {100, 0}}, {{100, 0}, {100, 100}}, {{100, 100}, {0, 100}}, {{0, 100}, {0, 0}}};
  std::vector<Segment> with_cross = square;
  with_cross.push_back({{-20, 50}, {120, 50}});  // Crosses two sides; in one view only...
  std::vector<Segment> cross_too = square;
  cross_too.push_back({{-20, 50}, {120, 50}});  // ... or in two.
  {
    const EdgeResult r = BuildEdges({with_cross, square}, {pts, pts});
    EXPECT_EQ(r.stats.single_view, 1);
    EXPECT_EQ(r.edges[0].size(), 4u);
    EXPECT_EQ(r.edges[1].size(), 4u);
  }
  {
    const EdgeResult r = BuildEdges({cross_too, cross_too}, {pts, pts});
    // The long edge 4-5 crosses the two vertical sides; the shorter sides win.
    EXPECT_EQ(r.stats.crossing_dropped, 2);
    EXPECT_EQ(r.edges[0].size(), 4u);
    for (const ViewEdge& e : r.edges[0])
      EXPECT_FALSE(e.a == 4 && e.b == 5);
  }
}

TEST(Edges, ASegmentEndingOnAnotherIsATJunctionCandidate) {
  const std::vector<ViewPoint> pts = {{0, 0, 0}, {1, 200, 0}};
  // A horizontal top from (0, 0) to (200, 0) and a vertical support ending on it at (80, 0.5),
  // with no corner there.
  const std::vector<Segment> segs = {{{0, 0}, {200, 0}}, {{80, 60}, {80, 0.5}}};
  const EdgeResult r = BuildEdges({segs, segs}, {pts, pts});
  ASSERT_EQ(r.tjunctions[0].size(), 1u);
  EXPECT_NEAR(r.tjunctions[0][0].x(), 80.0, 1e-9);
  EXPECT_NEAR(r.tjunctions[0][0].y(), 0.5, 1e-9);
}

}  // namespace
}  // namespace sv::photos
