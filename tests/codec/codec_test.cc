// PNG and JPEG encoding of the renderer's BGRA readback, through both libraries, checked by
// decoding with OpenCV: PNG is lossless and keeps alpha 0 on uncovered pixels; JPEG puts the
// background colour there.
#include "core/codec/codec.h"

#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/codec/opencv_encoders.h"
#include "core/util/error.h"
#include "tests/testing/testing.h"

namespace sv::codec {
namespace {

// The comparison encoders (EncodeImage's kOpenCv) are linked in on request.
const bool kOpenCvRegistered = (RegisterOpenCvEncoders(), true);

// A render-like BGRA image: a smooth textured region (alpha 255) with an antialiased edge
// (fractional alpha) and an uncovered right part (alpha 0, colour 0 as the renderer writes it).
cv::Mat RenderLike(int width, int height) {
  cv::Mat img(height, width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width / 2; ++x) {
      img.at<cv::Vec4b>(y, x) =
          cv::Vec4b(static_cast<uchar>((x * 2) % 256), static_cast<uchar>((y * 3) % 256),
                    static_cast<uchar>((x + y) % 256), 255);
    }
    img.at<cv::Vec4b>(y, width / 2) = cv::Vec4b(200, 100, 50, 128);  // Edge pixel.
  }
  return img;
}

cv::Mat Decode(const std::vector<std::uint8_t>& bytes) {
  return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
}

class CodecLibraries : public ::testing::TestWithParam<CodecLibrary> {};

TEST_P(CodecLibraries, PngIsLosslessAndKeepsAlphaZeroOnUncoveredPixels) {
  const cv::Mat img = RenderLike(96, 64);
  EncodeOptions options;
  options.format = ImageFormat::kPng;
  options.library = GetParam();
  for (int level : {0, 1, 6, 9}) {
    SCOPED_TRACE("level " + std::to_string(level));
    options.png_compression = level;
    const std::vector<std::uint8_t> png = EncodeImage(img, options);
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png[1], 'P');
    const cv::Mat back = Decode(png);
    ASSERT_EQ(back.type(), CV_8UC4);
    cv::Mat diff;
    cv::absdiff(back, img, diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << "lossless, channel order kept";
    EXPECT_EQ(back.at<cv::Vec4b>(10, 80)[3], 0);
    EXPECT_EQ(back.at<cv::Vec4b>(10, 48)[3], 128);
  }
}

TEST_P(CodecLibraries, JpegPutsTheBackgroundOnUncoveredPixels) {
  const cv::Mat img = RenderLike(96, 64);
  EncodeOptions options;
  options.format = ImageFormat::kJpeg;
  options.library = GetParam();
  options.jpeg_quality = 95;
  options.background = {10, 200, 30};  // r, g, b
  const std::vector<std::uint8_t> jpeg = EncodeImage(img, options);
  ASSERT_GT(jpeg.size(), 2u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  const cv::Mat back = Decode(jpeg);
  ASSERT_EQ(back.type(), CV_8UC3);
  // Flat 8x8 blocks away from the edge carry only the DC term: at quality 95 its quantisation
  // step is 2 (error <= 1), plus <= 1 from each YCbCr conversion and chroma upsampling near-flat.
  const cv::Rect flat(64, 16, 24, 32);  // >= 8 px from the covered region's edge.
  const cv::Scalar mean = cv::mean(back(flat));
  EXPECT_NEAR(mean[0], 30, 3);   // B
  EXPECT_NEAR(mean[1], 200, 3);  // G
  EXPECT_NEAR(mean[2], 10, 3);   // R
  cv::Mat diff;
  cv::absdiff(back(flat), cv::Scalar(30, 200, 10), diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, 3);

  options.jpeg_quality = 40;
  EXPECT_LT(EncodeImage(img, options).size(), jpeg.size()) << "quality option takes effect";
}

INSTANTIATE_TEST_SUITE_P(Libraries, CodecLibraries,
                         ::testing::Values(CodecLibrary::kNative, CodecLibrary::kOpenCv),
                         [](const auto& info) { return CodecLibraryName(info.param); });

TEST(Codec, BothJpegLibrariesAgree) {
  SCOPED_TRACE("seed " + std::to_string(sv::testing::TestSeed()));
  cv::Mat img = RenderLike(160, 120);
  cv::Mat noise(img.size(), CV_8UC4);
  cv::RNG rng(sv::testing::TestSeed());
  rng.fill(noise, cv::RNG::UNIFORM, 0, 8);
  img += noise;  // Some texture; alpha stays > 0 where it was 255 (saturates).
  EncodeOptions options;
  options.format = ImageFormat::kJpeg;
  options.library = CodecLibrary::kNative;
  const cv::Mat a = Decode(EncodeImage(img, options));
  options.library = CodecLibrary::kOpenCv;
  const cv::Mat b = Decode(EncodeImage(img, options));
  // Same libjpeg-turbo underneath, same quality and 4:2:0: the outputs should be (nearly) equal.
  EXPECT_GT(cv::PSNR(a, b), 45.0);
}

TEST(Codec, FlattenUsesStraightAlpha) {
  cv::Mat img(1, 3, CV_8UC4);
  img.at<cv::Vec4b>(0, 0) = {10, 20, 30, 255};
  img.at<cv::Vec4b>(0, 1) = {0, 0, 0, 0};
  img.at<cv::Vec4b>(0, 2) = {200, 100, 0, 128};
  const cv::Mat out = FlattenOnBackground(img, {255, 0, 50});  // r g b
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(50, 0, 255));
  // (200*128 + 50*127)/255 = 125.3; (100*128 + 0)/255 = 50.2; (0 + 255*127)/255 = 127.
  EXPECT_EQ(out.at<cv::Vec3b>(0, 2), cv::Vec3b(125, 50, 127));
  // Exhaustive check of the integer division against floating point for one channel.
  cv::Mat all(256, 256, CV_8UC4);
  for (int a = 0; a < 256; ++a)
    for (int c = 0; c < 256; ++c)
      all.at<cv::Vec4b>(a, c) = {uchar(c), uchar(c), uchar(c), uchar(a)};
  const cv::Mat flat = FlattenOnBackground(all, {77, 77, 77});
  for (int a = 0; a < 256; ++a) {
    for (int c = 0; c < 256; ++c) {
      const int expected = static_cast<int>(std::lround((c * a + 77.0 * (255 - a)) / 255.0));
      ASSERT_EQ(flat.at<cv::Vec3b>(a, c)[0], expected) << "c=" << c << " a=" << a;
    }
  }
}

// The native JPEG encoder reads the render's BGRA buffer itself (opaque images) or a flattened
// copy of it in the same layout: the same bytes as TurboJPEG given the flattened BGR image, on
// repeated calls (its per-thread buffers are reused), at growing sizes and past the size it
// reuses buffers for.
TEST(Codec, JpegFromTheBgraBufferEqualsTheFlattenedBgrEncode) {
  cv::Mat opaque = RenderLike(161, 97);  // Odd sizes: 4:2:0 edge blocks, unaligned rows.
  cv::Mat noise(opaque.size(), CV_8UC4);
  cv::RNG rng(sv::testing::TestSeed());
  rng.fill(noise, cv::RNG::UNIFORM, 0, 40);
  opaque += noise;
  cv::Mat transparent = opaque.clone();
  opaque.forEach<cv::Vec4b>([](cv::Vec4b& p, const int*) { p[3] = 255; });
  for (int y = 0; y < transparent.rows; ++y)  // Uncovered, antialiased and covered pixels.
    for (int x = 0; x < transparent.cols; ++x)
      transparent.at<cv::Vec4b>(y, x)[3] = x < 20 ? 0 : (x < 30 ? uchar(x * 8) : 255);
  const cv::Mat submatrix = opaque(cv::Rect(3, 5, 101, 77));  // Row stride != width * 4.
  cv::Mat larger, beyond_reuse;  // The latter past the per-thread buffers' 1920x1080.
  cv::resize(transparent, larger, cv::Size(333, 211), 0, 0, cv::INTER_NEAREST);
  cv::resize(transparent, beyond_reuse, cv::Size(1999, 1101), 0, 0, cv::INTER_NEAREST);
  for (int round = 0; round < 2; ++round) {
    for (const cv::Mat* img : std::initializer_list<const cv::Mat*>{
             &submatrix, &opaque, &transparent, &larger, &beyond_reuse, &transparent}) {
      for (const bool subsample : {true, false}) {
        EncodeOptions options;
        options.format = ImageFormat::kJpeg;
        options.library = CodecLibrary::kNative;
        options.jpeg_chroma_subsampling = subsample;
        options.background = {12, 200, 99};
        const std::vector<std::uint8_t> direct = EncodeImage(*img, options);
        const cv::Mat bgr = FlattenOnBackground(*img, options.background);
        tjhandle tj = tjInitCompress();
        ASSERT_NE(tj, nullptr);
        unsigned char* buf = nullptr;
        unsigned long size = 0;
        ASSERT_EQ(tjCompress2(tj, bgr.data, bgr.cols, int(bgr.step[0]), bgr.rows, TJPF_BGR, &buf,
                              &size, subsample ? TJSAMP_420 : TJSAMP_444, options.jpeg_quality, 0),
                  0);
        const std::vector<std::uint8_t> reference(buf, buf + size);
        tjFree(buf);
        tjDestroy(tj);
        EXPECT_EQ(direct, reference)
            << img->cols << "x" << img->rows << " subsample " << subsample << " round " << round;
      }
    }
  }
}

TEST(Codec, RefusesBadInputAndOptions) {
  EXPECT_THROW(EncodeImage(cv::Mat()), InputError);
  EXPECT_THROW(EncodeImage(cv::Mat(4, 4, CV_8UC3)), InputError);
  const cv::Mat img = RenderLike(16, 16);
  EncodeOptions options;
  options.format = ImageFormat::kJpeg;
  options.jpeg_quality = 0;
  EXPECT_THROW(EncodeImage(img, options), InputError);
  options.jpeg_quality = 101;
  EXPECT_THROW(EncodeImage(img, options), InputError);
  options = {};
  options.png_compression = 10;
  EXPECT_THROW(EncodeImage(img, options), InputError);
  options = {};
  options.format = ImageFormat::kJpeg;
  options.library = CodecLibrary::kOpenCv;
  options.jpeg_chroma_subsampling = false;
  EXPECT_THROW(EncodeImage(img, options), InputError);
  options.library = CodecLibrary::kNative;
  EXPECT_NO_THROW(EncodeImage(img, options));
}

TEST(Codec, ParsesNamesPathsAndColours) {
  EXPECT_EQ(ParseImageFormat("png"), ImageFormat::kPng);
  EXPECT_EQ(ParseImageFormat("jpg"), ImageFormat::kJpeg);
  EXPECT_EQ(ParseImageFormat("jpeg"), ImageFormat::kJpeg);
  EXPECT_THROW(ParseImageFormat("gif"), InputError);
  EXPECT_EQ(ImageFormatFromPath("out/a.PNG"), ImageFormat::kPng);
  EXPECT_EQ(ImageFormatFromPath("b.jpeg"), ImageFormat::kJpeg);
  EXPECT_THROW(ImageFormatFromPath("c.tiff"), InputError);
  EXPECT_STREQ(MimeType(ImageFormat::kJpeg), "image/jpeg");
  EXPECT_STREQ(MimeType(ImageFormat::kPng), "image/png");
  EXPECT_EQ(ParseRgb("#ff8000"), (Rgb{255, 128, 0}));
  EXPECT_EQ(ParseRgb("00FF10"), (Rgb{0, 255, 16}));
  EXPECT_EQ(ParseRgb("1,2,255"), (Rgb{1, 2, 255}));
  for (const char* bad : {"", "#ff80", "1,2", "1,2,256", "-1,0,0", "red", "#gg0000", "1,2,3x"}) {
    EXPECT_THROW(ParseRgb(bad), InputError) << bad;
  }
  EXPECT_EQ(ParseCodecLibrary("native"), CodecLibrary::kNative);
  EXPECT_THROW(ParseCodecLibrary("stb"), InputError);
}

}  // namespace
}  // namespace sv::codec
