// The scene images' decoder and writer (core/codec/image_file.h) against OpenCV imgcodecs, which
// the scene loader used before: for every format and pixel layout a scene may hold, the decoded
// pixels are exactly cv::imdecode(IMREAD_COLOR)'s, EXIF orientation included; broken files decode
// to nothing; what the writer writes reads back as the same pixels.
#include "core/codec/image_file.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/util/error.h"
#include "tests/testing/testing.h"

namespace sv::codec {
namespace {

// Noise with smooth structure (as photographs have), seeded from the test's name.
cv::Mat Picture(int type, int width = 61, int height = 47) {
  std::mt19937_64 rng = ::sv::testing::TestRng();
  cv::Mat m(height, width, type);
  const int depth_max = CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255;
  std::uniform_int_distribution<int> d(0, depth_max);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width * m.channels(); ++x) {
      const int v = (d(rng) + (x * 37 + y * 11) % (depth_max + 1)) / 2;
      if (CV_MAT_DEPTH(type) == CV_16U)
        m.ptr<std::uint16_t>(y)[x] = std::uint16_t(v);
      else
        m.ptr<std::uint8_t>(y)[x] = std::uint8_t(v);
    }
  return m;
}

std::vector<std::uint8_t> CvEncode(const cv::Mat& m, const std::string& ext,
                                   const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(ext, m, out, params));
  return out;
}

void ExpectSameAsOpenCv(const std::vector<std::uint8_t>& bytes, const std::string& what) {
  const cv::Mat ours = DecodeImageBgr(bytes.data(), bytes.size());
  const cv::Mat theirs = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_FALSE(theirs.empty()) << what;
  ASSERT_FALSE(ours.empty()) << what;
  ASSERT_EQ(ours.type(), CV_8UC3) << what;
  ASSERT_EQ(ours.size(), theirs.size()) << what;
  EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0) << what;
}

TEST(ImageFile, PngOfEveryLayoutDecodesAsOpenCvDoes) {
  for (int type : {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4})
    ExpectSameAsOpenCv(CvEncode(Picture(type), ".png"), "PNG type " + std::to_string(type));
}

TEST(ImageFile, JpegColourAndGreyDecodeAsOpenCvDoes) {
  for (int type : {CV_8UC1, CV_8UC3})
    for (int quality : {50, 95})
      ExpectSameAsOpenCv(
          CvEncode(Picture(type, 64, 48), ".jpg", {cv::IMWRITE_JPEG_QUALITY, quality}),
          "JPEG type " + std::to_string(type) + " quality " + std::to_string(quality));
}

// A JPEG with an EXIF APP1 segment carrying `orientation` right after its SOI marker.
std::vector<std::uint8_t> WithOrientation(std::vector<std::uint8_t> jpeg, int orientation,
                                          bool little_endian) {
  std::vector<std::uint8_t> tiff = little_endian
                                       ? std::vector<std::uint8_t>{'I', 'I', 42, 0, 8, 0, 0, 0}
                                       : std::vector<std::uint8_t>{'M', 'M', 0, 42, 0, 0, 0, 8};
  const auto u16 = [&](unsigned v) {
    if (little_endian) {
      tiff.push_back(std::uint8_t(v & 255));
      tiff.push_back(std::uint8_t(v >> 8));
    } else {
      tiff.push_back(std::uint8_t(v >> 8));
      tiff.push_back(std::uint8_t(v & 255));
    }
  };
  u16(1);          // One entry.
  u16(0x0112);     // Orientation
  u16(3);          // SHORT
  u16(1), u16(0);  // count = 1 (32 bits)
  u16(unsigned(orientation)), u16(0);
  u16(0), u16(0);  // No next IFD.
  std::vector<std::uint8_t> app1 = {0xFF, 0xE1, 0, 0, 'E', 'x', 'i', 'f', 0, 0};
  app1.insert(app1.end(), tiff.begin(), tiff.end());
  const std::size_t len = app1.size() - 2;
  app1[2] = std::uint8_t(len >> 8);
  app1[3] = std::uint8_t(len & 255);
  jpeg.insert(jpeg.begin() + 2, app1.begin(), app1.end());
  return jpeg;
}

TEST(ImageFile, JpegExifOrientationIsAppliedAsOpenCvDoes) {
  const auto jpeg = CvEncode(Picture(CV_8UC3, 64, 40), ".jpg");
  for (int orientation = 1; orientation <= 8; ++orientation)
    for (bool le : {true, false}) {
      const auto bytes = WithOrientation(jpeg, orientation, le);
      ExpectSameAsOpenCv(bytes, "orientation " + std::to_string(orientation));
      const cv::Mat m = DecodeImageBgr(bytes.data(), bytes.size());
      EXPECT_EQ(m.cols, orientation >= 5 ? 40 : 64) << orientation;
    }
}

TEST(ImageFile, PgmAndPpmBinaryAndAsciiDecodeAsOpenCvDoes) {
  for (int binary : {1, 0}) {
    ExpectSameAsOpenCv(CvEncode(Picture(CV_8UC1), ".pgm", {cv::IMWRITE_PXM_BINARY, binary}),
                       "PGM binary " + std::to_string(binary));
    ExpectSameAsOpenCv(CvEncode(Picture(CV_8UC3), ".ppm", {cv::IMWRITE_PXM_BINARY, binary}),
                       "PPM binary " + std::to_string(binary));
  }
  // A comment in the header.
  const std::string pgm = "P5\n# made by hand\n3 2\n255\n";
  std::vector<std::uint8_t> bytes(pgm.begin(), pgm.end());
  for (std::uint8_t v : {0, 50, 100, 150, 200, 250})
    bytes.push_back(v);
  ExpectSameAsOpenCv(bytes, "PGM with a comment");
}

TEST(ImageFile, BrokenFilesDecodeToNothing) {
  const auto png = CvEncode(Picture(CV_8UC3), ".png");
  const auto pgm = CvEncode(Picture(CV_8UC1), ".pgm");
  for (const auto& [what, bytes] : std::vector<std::pair<std::string, std::vector<std::uint8_t>>>{
           {"truncated PNG", {png.begin(), png.begin() + long(png.size() / 2)}},
           {"truncated PGM", {pgm.begin(), pgm.end() - 10}},
           {"JPEG header only", {0xFF, 0xD8, 0xFF, 0xE0, 0, 2}},
           {"not an image", {'h', 'e', 'l', 'l', 'o'}},
           {"PGM with maxval 0", {'P', '5', ' ', '1', ' ', '1', ' ', '0', ' ', 0}},
           {"empty", {}}})
    EXPECT_TRUE(DecodeImageBgr(bytes.data(), bytes.size()).empty()) << what;
}

TEST(ImageFile, WrittenFilesReadBackAsTheSamePixels) {
  for (const auto& [type, ext] : std::vector<std::pair<int, std::string>>{{CV_8UC1, ".png"},
                                                                          {CV_8UC3, ".png"},
                                                                          {CV_8UC4, ".png"},
                                                                          {CV_16UC1, ".png"},
                                                                          {CV_8UC1, ".pgm"},
                                                                          {CV_8UC3, ".ppm"},
                                                                          {CV_8UC3, ".PNG"}}) {
    const cv::Mat m = Picture(type);
    const auto bytes = EncodeImageFile(m, ext);
    const cv::Mat back = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(back.type(), m.type()) << ext << " " << type;
    EXPECT_EQ(cv::norm(back, m, cv::NORM_INF), 0.0) << ext << " " << type;
  }
  // JPEG is lossy: the bytes cv::imwrite wrote (quality 95, 4:2:0, the accurate integer DCT),
  // colour and grey.
  const cv::Mat m = Picture(CV_8UC3, 64, 48);
  for (const cv::Mat& image : {m, Picture(CV_8UC1, 64, 48)}) {
    cv::Mat smooth;
    cv::GaussianBlur(image, smooth, cv::Size(5, 5), 2.0);
    const auto jpg = EncodeImageFile(smooth, ".jpg");
    EXPECT_EQ(jpg, CvEncode(smooth, ".jpg")) << "channels " << image.channels();
    EXPECT_EQ(DecodeImageBgr(jpg.data(), jpg.size()).size(), smooth.size());
  }
  EXPECT_THROW(EncodeImageFile(m, ".tif"), InputError);
  EXPECT_THROW(EncodeImageFile(Picture(CV_8UC3), ".pgm"), InputError);
  EXPECT_THROW(EncodeImageFile(cv::Mat(), ".png"), InputError);
}

}  // namespace
}  // namespace sv::codec
