#include "core/codec/codec.h"

#include <png.h>
#include <turbojpeg.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "core/codec/opencv_encoders.h"
#include "core/util/error.h"
#include "core/util/strings.h"

namespace sv::codec {
namespace {

void CheckInput(const cv::Mat& bgra, const EncodeOptions& options) {
  if (bgra.empty() || bgra.type() != CV_8UC4) {
    throw InputError("encoding: expected a non-empty CV_8UC4 (BGRA) image, got type " +
                     std::to_string(bgra.type()) + " of " + std::to_string(bgra.cols) + "x" +
                     std::to_string(bgra.rows));
  }
  if (options.jpeg_quality < 1 || options.jpeg_quality > 100) {
    throw InputError(
        "quality " + std::to_string(options.jpeg_quality) + " is outside the JPEG range 1..100",
        "quality");
  }
  if (options.png_compression < 0 || options.png_compression > 9) {
    throw InputError(
        "PNG compression level " + std::to_string(options.png_compression) + " is outside 0..9",
        "png_compression");
  }
}

// x / 255 rounded to nearest, exact for 0 <= x <= 65535.
inline std::uint32_t Div255(std::uint32_t x) {
  x += 128;
  return (x + (x >> 8)) >> 8;
}

// One pixel of `in` (B, G, R, straight alpha) over the background bg (B, G, R) into out[0..2]:
// (c * a + bg * (255 - a)) / 255, rounded.
inline void FlattenPixel(const std::uint8_t* in, const std::uint32_t bg[3], std::uint8_t* out) {
  const std::uint32_t a = in[3];
  for (int c = 0; c < 3; ++c)
    out[c] = static_cast<std::uint8_t>(Div255(in[c] * a + bg[c] * (255 - a)));
}

// ---- libpng ----------------------------------------------------------------------------------

void PngWrite(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + length);
}
void PngFlush(png_structp) {}

struct PngErrorState {
  char message[256] = "libpng error";
};
void PngError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof(state->message), "libpng: %s", message);
  png_longjmp(png, 1);
}
void PngWarning(png_structp, png_const_charp) {}

std::vector<std::uint8_t> EncodePngNative(const cv::Mat& bgra, const EncodeOptions& options) {
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<size_t>(bgra.total()) * 2);
  std::vector<png_bytep> rows(static_cast<size_t>(bgra.rows));
  for (int y = 0; y < bgra.rows; ++y)
    rows[static_cast<size_t>(y)] = const_cast<png_bytep>(bgra.ptr(y));
  PngErrorState error_state;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &error_state, PngError, PngWarning);
  if (png == nullptr) throw std::runtime_error("png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, info ? &info : nullptr);
    throw std::runtime_error(error_state.message);
  }
  png_set_write_fn(png, &out, PngWrite, PngFlush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(bgra.cols), static_cast<png_uint_32>(bgra.rows),
               8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, options.png_compression);
  // Fast levels use one filter (SUB) instead of libpng's adaptive choice among all five: on
  // photographs it compresses within 4% of the adaptive choice at 70% of its time (measured on
  // Merton at 768x576, level 1). Levels >= 6 ask for size, so they get the adaptive filters.
  png_set_filter(png, PNG_FILTER_TYPE_BASE,
                 options.png_compression == 0  ? PNG_FILTER_NONE
                 : options.png_compression < 6 ? PNG_FILTER_SUB
                                               : PNG_ALL_FILTERS);
  png_write_info(png, info);
  png_set_bgr(png);  // The buffer is B G R A; PNG stores R G B A.
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

// ---- TurboJPEG -------------------------------------------------------------------------------

// One compressor per thread: tjInitCompress allocates, and handles are not thread-safe.
struct TurboJpegCompressor {
  tjhandle handle = tjInitCompress();
  ~TurboJpegCompressor() {
    if (handle) tjDestroy(handle);
  }
};

// Images up to this many pixels encode through per-thread buffers that are kept and reused (the
// service renders on a few threads; a fresh multi-megabyte buffer per frame cost first-touch page
// faults and a memset); larger ones through buffers of their own, so that one huge render does
// not leave tens of megabytes behind on every thread. 1920x1080: about 8 MB per thread.
constexpr long kReusedBufferPixels = 1920L * 1080L;

bool ReusesBuffers(const cv::Mat& image) {
  return long(image.cols) * long(image.rows) <= kReusedBufferPixels;
}

// `image`: CV_8UC3 (B, G, R) or CV_8UC4 (B, G, R and a byte TurboJPEG skips). TurboJPEG writes
// into a buffer of its worst-case size (per thread, reused, for ReusesBuffers images), and the
// answer is the copy of the bytes it wrote.
std::vector<std::uint8_t> EncodeJpegNative(const cv::Mat& image, const EncodeOptions& options) {
  thread_local TurboJpegCompressor compressor;
  thread_local std::unique_ptr<unsigned char[]> reused;
  thread_local unsigned long reused_size = 0;
  if (compressor.handle == nullptr) throw std::runtime_error("tjInitCompress failed");
  const int subsampling = options.jpeg_chroma_subsampling ? TJSAMP_420 : TJSAMP_444;
  const unsigned long worst = tjBufSize(image.cols, image.rows, subsampling);
  std::unique_ptr<unsigned char[]> own;
  unsigned char* buffer = nullptr;
  if (ReusesBuffers(image)) {
    if (reused_size < worst) {
      reused.reset(new unsigned char[worst]);
      reused_size = worst;
    }
    buffer = reused.get();
  } else {
    own.reset(new unsigned char[worst]);
    buffer = own.get();
  }
  unsigned long size = worst;
  const int format = image.channels() == 4 ? TJPF_BGRX : TJPF_BGR;
  // NOREALLOC: tjBufSize is the worst case, so TurboJPEG writes straight into the buffer.
  if (tjCompress2(compressor.handle, image.data, image.cols, static_cast<int>(image.step[0]),
                  image.rows, format, &buffer, &size, subsampling, options.jpeg_quality,
                  TJFLAG_NOREALLOC) != 0) {
    throw std::runtime_error(std::string("TurboJPEG: ") + tjGetErrorStr2(compressor.handle));
  }
  return std::vector<std::uint8_t>(buffer, buffer + size);
}

// ---- OpenCV (registered by opencv_encoders.cc when a program asks for it) -------------------

detail::OpenCvEncodeFn g_opencv_encode = nullptr;

std::vector<std::uint8_t> EncodeOpenCv(const cv::Mat& image, const char* ext, int level) {
  if (!g_opencv_encode)
    throw InputError(
        "the OpenCV encoders are not linked into this program (they pull OpenCV imgcodecs in; "
        "only the benchmark and tests that compare them call codec::RegisterOpenCvEncoders): "
        "use the native codec",
        "codec");
  return g_opencv_encode(image, ext, level);
}

}  // namespace

void detail::SetOpenCvEncoder(OpenCvEncodeFn encode) {
  g_opencv_encode = encode;
}

ImageFormat ParseImageFormat(const std::string& text, const std::string& field) {
  if (text == "png") return ImageFormat::kPng;
  if (text == "jpeg" || text == "jpg") return ImageFormat::kJpeg;
  throw InputError(field + ": image format '" + text + "' is not one of png, jpeg", field);
}

ImageFormat ImageFormatFromPath(const std::filesystem::path& path) {
  const std::string ext = AsciiLower(path.extension().string());
  if (ext == ".png") return ImageFormat::kPng;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::kJpeg;
  throw InputError("output file '" + path.string() + "' must end in .png, .jpg or .jpeg (got '" +
                   ext + "')");
}

const char* ImageFormatName(ImageFormat format) {
  return format == ImageFormat::kPng ? "png" : "jpeg";
}

const char* MimeType(ImageFormat format) {
  return format == ImageFormat::kPng ? "image/png" : "image/jpeg";
}

CodecLibrary ParseCodecLibrary(const std::string& text, const std::string& field) {
  if (text == "auto") return CodecLibrary::kAuto;
  if (text == "opencv") return CodecLibrary::kOpenCv;
  if (text == "native") return CodecLibrary::kNative;
  throw InputError(field + ": codec library '" + text + "' is not one of auto, opencv, native",
                   field);
}

const char* CodecLibraryName(CodecLibrary library) {
  switch (library) {
    case CodecLibrary::kAuto:
      return "auto";
    case CodecLibrary::kOpenCv:
      return "opencv";
    case CodecLibrary::kNative:
      return "native";
  }
  return "?";
}

Rgb ParseRgb(const std::string& text, const std::string& field) {
  auto fail = [&]() -> Rgb {
    throw InputError(field + ": colour '" + text + "' is not #rrggbb, rrggbb or r,g,b (0..255)",
                     field);
  };
  std::string s = text;
  if (!s.empty() && s[0] == '#') s.erase(0, 1);
  if (s.size() == 6 && s.find_first_not_of("0123456789abcdefABCDEF") == std::string::npos) {
    const unsigned long v = std::stoul(s, nullptr, 16);
    return {static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>((v >> 8) & 0xff),
            static_cast<std::uint8_t>(v & 0xff)};
  }
  int c[3];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d%c", &c[0], &c[1], &c[2], &tail) == 3) {
    for (int v : c) {
      if (v < 0 || v > 255) return fail();
    }
    return {static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]),
            static_cast<std::uint8_t>(c[2])};
  }
  return fail();
}

namespace {

bool IsOpaque(const cv::Mat& bgra) {
  for (int y = 0; y < bgra.rows; ++y) {
    const std::uint8_t* p = bgra.ptr<std::uint8_t>(y);
    std::uint8_t all = 255;
    for (int x = 0; x < bgra.cols; ++x)
      all &= p[4 * x + 3];
    if (all != 255) return false;
  }
  return true;
}

// bgra composited over `background` with its straight alpha (FlattenPixel), into *out (CV_8UC4,
// alpha 255; its allocation reused): opaque pixels copied and uncovered ones set to the
// background word by word, then the few partial ones (antialiased edges) blended.
void FlattenOnBackgroundBgrx(const cv::Mat& bgra, Rgb background, cv::Mat* out) {
  out->create(bgra.size(), CV_8UC4);
  const std::uint32_t bg[3] = {background.b, background.g, background.r};
  const std::uint8_t bg_px[4] = {background.b, background.g, background.r, 255};
  std::uint32_t bg_word;
  std::memcpy(&bg_word, bg_px, 4);
  for (int y = 0; y < bgra.rows; ++y) {
    const std::uint8_t* in = bgra.ptr<std::uint8_t>(y);
    std::uint8_t* o = out->ptr<std::uint8_t>(y);
    for (int x = 0; x < bgra.cols; ++x) {
      std::uint32_t px;
      std::memcpy(&px, in + 4 * x, 4);
      const std::uint32_t w = in[4 * x + 3] == 255 ? px : bg_word;
      std::memcpy(o + 4 * x, &w, 4);
    }
    for (int x = 0; x < bgra.cols; ++x) {
      const std::uint32_t a = in[4 * x + 3];
      if (a != 0 && a != 255) FlattenPixel(in + 4 * x, bg, o + 4 * x);
    }
  }
}

}  // namespace

cv::Mat FlattenOnBackground(const cv::Mat& bgra, Rgb background) {
  if (bgra.type() != CV_8UC4) {
    throw InputError("flattening: expected CV_8UC4 (BGRA), got type " +
                     std::to_string(bgra.type()));
  }
  cv::Mat bgrx, bgr(bgra.size(), CV_8UC3);
  FlattenOnBackgroundBgrx(bgra, background, &bgrx);
  const int from_to[] = {0, 0, 1, 1, 2, 2};
  cv::mixChannels(&bgrx, 1, &bgr, 1, from_to, 3);
  return bgr;
}

std::vector<std::uint8_t> EncodeImage(const cv::Mat& bgra, const EncodeOptions& options) {
  CheckInput(bgra, options);
  const bool native = options.library != CodecLibrary::kOpenCv;
  if (options.format == ImageFormat::kPng) {
    if (native) return EncodePngNative(bgra, options);
    // OpenCV's own default is level 1 with the Z_RLE strategy; passing any level explicitly
    // switches it to the default strategy, which is slower, so level 1 passes nothing.
    if (options.png_compression == 1) return EncodeOpenCv(bgra, ".png", -1);
    return EncodeOpenCv(bgra, ".png", options.png_compression);
  }
  if (native) {
    // Straight from the render's buffer (TJPF_BGRX) when every pixel is opaque; else flattened
    // onto the background into a buffer of the same layout (per thread, reused, for
    // ReusesBuffers images).
    if (IsOpaque(bgra)) return EncodeJpegNative(bgra, options);
    thread_local cv::Mat reused;
    cv::Mat own;
    cv::Mat& flat = ReusesBuffers(bgra) ? reused : own;
    FlattenOnBackgroundBgrx(bgra, options.background, &flat);
    return EncodeJpegNative(flat, options);
  }
  const cv::Mat bgr = FlattenOnBackground(bgra, options.background);
  // OpenCV 4.6 has no sampling-factor option; its libjpeg defaults are 4:2:0.
  if (!options.jpeg_chroma_subsampling) {
    throw InputError("JPEG 4:4:4 (no chroma subsampling) needs the native codec, not opencv",
                     "codec");
  }
  return EncodeOpenCv(bgr, ".jpg", options.jpeg_quality);
}

}  // namespace sv::codec
