#include "core/codec/image_file.h"

#include <png.h>
#include <turbojpeg.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <csetjmp>
#include <cstring>
#include <string>

#include "core/util/error.h"
#include "core/util/strings.h"

namespace sv::codec {
namespace {

// ---- PNG -------------------------------------------------------------------------------------

struct PngReader {
  const std::uint8_t* data;
  std::size_t size, pos;
};
void PngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* r = static_cast<PngReader*>(png_get_io_ptr(png));
  if (r->size - r->pos < n) png_error(png, "truncated");
  std::memcpy(out, r->data + r->pos, n);
  r->pos += n;
}
void PngFail(png_structp png, png_const_charp) {
  png_longjmp(png, 1);
}
void PngQuiet(png_structp, png_const_charp) {}

// As PngWriteJob below: the decoder's state, reached only through a pointer across the setjmp.
struct PngReadJob {
  png_structp png;
  png_infop info;
  PngReader* reader;
  cv::Mat* out;
  std::vector<png_bytep>* rows;
};
bool RunPngRead(const PngReadJob* job) {
  if (setjmp(png_jmpbuf(job->png))) return false;
  png_structp png = job->png;
  png_infop info = job->info;
  png_set_read_fn(png, job->reader, PngRead);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int color = png_get_color_type(png, info);
  // The transforms of OpenCV's PNG decoder for IMREAD_COLOR: palette and low-bit grey expanded
  // (png_set_expand, which also turns a tRNS chunk into alpha), 16 bits to their high byte,
  // alpha dropped, grey to three channels, B G R order.
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (color == PNG_COLOR_TYPE_GRAY || color == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != std::size_t(w) * 3 || w > (1u << 30) || h > (1u << 30))
    return false;
  job->out->create(int(h), int(w), CV_8UC3);
  job->rows->resize(h);
  for (png_uint_32 y = 0; y < h; ++y)
    (*job->rows)[y] = job->out->ptr(int(y));
  png_read_image(png, job->rows->data());
  png_read_end(png, nullptr);
  return true;
}

cv::Mat DecodePng(const std::uint8_t* data, std::size_t size) {
  PngReader reader{data, size, 0};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, PngFail, PngQuiet);
  if (!png) return {};
  png_infop info = png_create_info_struct(png);
  cv::Mat out;
  std::vector<png_bytep> rows;
  const PngReadJob job{png, info, &reader, &out, &rows};
  const bool ok = info && RunPngRead(&job);
  png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  return ok ? out : cv::Mat();
}

// How a cv::Mat type is written as PNG.
struct PngLayout {
  int color, depth;
};
PngLayout PngLayoutOf(const cv::Mat& image) {
  switch (image.type()) {
    case CV_8UC1:
      return {PNG_COLOR_TYPE_GRAY, 8};
    case CV_8UC3:
      return {PNG_COLOR_TYPE_RGB, 8};
    case CV_8UC4:
      return {PNG_COLOR_TYPE_RGB_ALPHA, 8};
    case CV_16UC1:
      return {PNG_COLOR_TYPE_GRAY, 16};
    default:
      throw InputError("PNG: cannot write an image of OpenCV type " + std::to_string(image.type()) +
                       " (accepted: 8-bit grey, BGR, BGRA; 16-bit grey)");
  }
}

// Everything libpng may longjmp out of, reached only through this struct: no local of the caller
// is live across the setjmp (a local changed between setjmp and longjmp is indeterminate after
// it, and GCC's -Wclobbered flags every one that might be kept in a register).
struct PngWriteJob {
  png_structp png;
  png_infop info;
  const cv::Mat* image;
  PngLayout layout;
  png_bytep* rows;
  std::vector<std::uint8_t>* out;
};
void PngWriteBytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void PngFlush(png_structp) {}
bool RunPngWrite(const PngWriteJob* job) {
  if (setjmp(png_jmpbuf(job->png))) return false;
  png_set_write_fn(job->png, job->out, PngWriteBytes, PngFlush);
  png_set_IHDR(job->png, job->info, png_uint_32(job->image->cols), png_uint_32(job->image->rows),
               job->layout.depth, job->layout.color, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // cv::imwrite's defaults for PNG: zlib level 1 with the run-length strategy.
  png_set_compression_level(job->png, 1);
  png_set_compression_strategy(job->png, Z_RLE);
  png_write_info(job->png, job->info);
  if (job->layout.color != PNG_COLOR_TYPE_GRAY) png_set_bgr(job->png);
  // Host (little-endian) samples; PNG stores big-endian.
  if (job->layout.depth == 16) png_set_swap(job->png);
  png_write_image(job->png, job->rows);
  png_write_end(job->png, nullptr);
  return true;
}

std::vector<std::uint8_t> EncodePng(const cv::Mat& image) {
  const PngLayout layout = PngLayoutOf(image);
  std::vector<std::uint8_t> out;
  std::vector<png_bytep> rows(std::size_t(image.rows));
  for (int y = 0; y < image.rows; ++y)
    rows[std::size_t(y)] = const_cast<png_bytep>(image.ptr(y));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, PngFail, PngQuiet);
  if (!png) throw std::runtime_error("png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  const PngWriteJob job{png, info, &image, layout, rows.data(), &out};
  const bool ok = info && RunPngWrite(&job);
  png_destroy_write_struct(&png, info ? &info : nullptr);
  if (!ok)
    throw std::runtime_error("libpng failed to encode a " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + " image");
  return out;
}

// ---- JPEG ------------------------------------------------------------------------------------

struct TurboJpeg {
  tjhandle handle;
  explicit TurboJpeg(bool compress) : handle(compress ? tjInitCompress() : tjInitDecompress()) {}
  ~TurboJpeg() {
    if (handle) tjDestroy(handle);
  }
};

// The EXIF orientation (1..8) of a JPEG's APP1 segment; 1 when there is none.
int ExifOrientation(const std::uint8_t* b, std::size_t n) {
  std::size_t i = 2;
  while (i + 4 <= n && b[i] == 0xFF) {
    const std::uint8_t marker = b[i + 1];
    if (marker == 0xDA || marker == 0xD9) break;  // Start of scan: no more metadata.
    const std::size_t len = (std::size_t(b[i + 2]) << 8) | b[i + 3];
    if (len < 2 || i + 2 + len > n) break;
    const std::uint8_t* s = b + i + 4;
    const std::size_t sn = len - 2;
    if (marker == 0xE1 && sn >= 14 && std::memcmp(s, "Exif\0\0", 6) == 0) {
      const std::uint8_t* t = s + 6;  // The TIFF header.
      const std::size_t tn = sn - 6;
      const bool le = t[0] == 'I' && t[1] == 'I';
      if (!le && !(t[0] == 'M' && t[1] == 'M')) return 1;
      const auto u16 = [&](std::size_t o) -> unsigned {
        return le ? t[o] | (t[o + 1] << 8) : (t[o] << 8) | t[o + 1];
      };
      const auto u32 = [&](std::size_t o) -> std::size_t {
        return le ? std::size_t(t[o]) | (std::size_t(t[o + 1]) << 8) |
                        (std::size_t(t[o + 2]) << 16) | (std::size_t(t[o + 3]) << 24)
                  : (std::size_t(t[o]) << 24) | (std::size_t(t[o + 1]) << 16) |
                        (std::size_t(t[o + 2]) << 8) | std::size_t(t[o + 3]);
      };
      const std::size_t ifd = u32(4);
      if (ifd + 2 > tn) return 1;
      const unsigned entries = u16(ifd);
      for (unsigned e = 0; e < entries; ++e) {
        const std::size_t o = ifd + 2 + 12 * std::size_t(e);
        if (o + 12 > tn) return 1;
        if (u16(o) == 0x0112) {  // Orientation, SHORT.
          const unsigned v = u16(o + 8);
          return v >= 1 && v <= 8 ? int(v) : 1;
        }
      }
      return 1;
    }
    i += 2 + len;
  }
  return 1;
}

// OpenCV's ExifTransform, case by case.
void ApplyOrientation(int orientation, cv::Mat& img) {
  switch (orientation) {
    case 2:
      cv::flip(img, img, 1);
      break;
    case 3:
      cv::flip(img, img, -1);
      break;
    case 4:
      cv::flip(img, img, 0);
      break;
    case 5:
      cv::transpose(img, img);
      break;
    case 6:
      cv::transpose(img, img);
      cv::flip(img, img, 1);
      break;
    case 7:
      cv::transpose(img, img);
      cv::flip(img, img, -1);
      break;
    case 8:
      cv::transpose(img, img);
      cv::flip(img, img, 0);
      break;
    default:
      break;
  }
}

cv::Mat DecodeJpeg(const std::uint8_t* data, std::size_t size) {
  thread_local TurboJpeg tj(false);
  if (!tj.handle) return {};
  int w = 0, h = 0, subsampling = 0, colorspace = 0;
  auto* src = const_cast<unsigned char*>(data);
  if (tjDecompressHeader3(tj.handle, src, static_cast<unsigned long>(size), &w, &h, &subsampling,
                          &colorspace) != 0 ||
      w <= 0 || h <= 0)
    return {};
  cv::Mat out;
  // A warning (extraneous bytes, a premature end filled with grey) still gives a whole image, as
  // libjpeg gives OpenCV; only errors refuse it.
  const auto ok = [&](int rc) { return rc == 0 || tjGetErrorCode(tj.handle) == TJERR_WARNING; };
  if (colorspace == TJCS_CMYK || colorspace == TJCS_YCCK) {
    cv::Mat cmyk(h, w, CV_8UC4);
    if (!ok(tjDecompress2(tj.handle, src, static_cast<unsigned long>(size), cmyk.data, w,
                          int(cmyk.step[0]), h, TJPF_CMYK, 0)))
      return {};
    // OpenCV's icvCvt_CMYK2BGR_8u_C4C3R (Adobe's inverted CMYK, as libjpeg hands it out).
    out.create(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* c = cmyk.ptr(y);
      std::uint8_t* o = out.ptr(y);
      for (int x = 0; x < w; ++x, c += 4, o += 3) {
        const int k = c[3];
        o[2] = std::uint8_t(k - ((255 - c[0]) * k >> 8));
        o[1] = std::uint8_t(k - ((255 - c[1]) * k >> 8));
        o[0] = std::uint8_t(k - ((255 - c[2]) * k >> 8));
      }
    }
  } else {
    out.create(h, w, CV_8UC3);
    if (!ok(tjDecompress2(tj.handle, src, static_cast<unsigned long>(size), out.data, w,
                          int(out.step[0]), h, TJPF_BGR, 0)))
      return {};
  }
  ApplyOrientation(ExifOrientation(data, size), out);
  return out;
}

std::vector<std::uint8_t> EncodeJpeg(const cv::Mat& image) {
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw InputError("JPEG: cannot write an image of OpenCV type " + std::to_string(image.type()) +
                     " (accepted: 8-bit grey or BGR)");
  thread_local TurboJpeg tj(true);
  if (!tj.handle) throw std::runtime_error("tjInitCompress failed");
  const bool grey = image.channels() == 1;
  const int subsampling = grey ? TJSAMP_GRAY : TJSAMP_420;
  std::vector<std::uint8_t> out(tjBufSize(image.cols, image.rows, subsampling));
  unsigned char* buffer = out.data();
  unsigned long size = out.size();
  // cv::imwrite's JPEG: quality 95, 4:2:0, and libjpeg's accurate integer DCT (TurboJPEG's
  // default is the fast one, which gives other pixels): with these, the same bytes.
  if (tjCompress2(tj.handle, image.data, image.cols, int(image.step[0]), image.rows,
                  grey ? TJPF_GRAY : TJPF_BGR, &buffer, &size, subsampling, 95,
                  TJFLAG_NOREALLOC | TJFLAG_ACCURATEDCT) != 0)
    throw std::runtime_error(std::string("TurboJPEG: ") + tjGetErrorStr2(tj.handle));
  out.resize(size);
  return out;
}

// ---- PNM -------------------------------------------------------------------------------------

// P2 / P3 (ASCII) and P5 / P6 (binary) with maxval 1..65535.
cv::Mat DecodePnm(const std::uint8_t* b, std::size_t n) {
  if (n < 3 || b[0] != 'P') return {};
  const char kind = char(b[1]);
  if (kind != '2' && kind != '3' && kind != '5' && kind != '6') return {};
  const int channels = kind == '3' || kind == '6' ? 3 : 1;
  std::size_t i = 2;
  const auto skip = [&] {
    for (;;) {
      while (i < n && std::isspace(b[i]))
        ++i;
      if (i < n && b[i] == '#') {
        while (i < n && b[i] != '\n')
          ++i;
        continue;
      }
      return;
    }
  };
  const auto number = [&](long long* v) {
    skip();
    if (i >= n || !std::isdigit(b[i])) return false;
    *v = 0;
    while (i < n && std::isdigit(b[i]) && *v < (1ll << 31))
      *v = *v * 10 + (b[i++] - '0');
    return true;
  };
  long long w = 0, h = 0, maxval = 0;
  if (!number(&w) || !number(&h) || !number(&maxval)) return {};
  if (w <= 0 || h <= 0 || w > (1 << 30) || h > (1 << 30) || maxval <= 0 || maxval > 65535)
    return {};
  const bool binary = kind == '5' || kind == '6';
  if (binary) {
    if (i >= n || !std::isspace(b[i])) return {};
    ++i;  // Exactly one whitespace character before the samples.
  }
  const std::size_t samples = std::size_t(w) * std::size_t(h) * std::size_t(channels);
  const std::size_t bytes_per = maxval > 255 ? 2 : 1;
  if (binary && n - i < samples * bytes_per) return {};
  cv::Mat out(int(h), int(w), CV_8UC3);
  const auto scale = [maxval](long long v) {
    if (v > maxval) v = maxval;
    return std::uint8_t(maxval == 255 ? v : (v * 255 + maxval / 2) / maxval);
  };
  for (int y = 0; y < h; ++y) {
    std::uint8_t* o = out.ptr(y);
    for (int x = 0; x < w; ++x, o += 3) {
      std::uint8_t c[3];
      for (int k = 0; k < channels; ++k) {
        long long v = 0;
        if (binary) {
          v = bytes_per == 2 ? (static_cast<long long>(b[i]) << 8) | b[i + 1] : b[i];
          i += bytes_per;
        } else if (!number(&v)) {
          return {};
        }
        c[k] = scale(v);
      }
      if (channels == 1) c[1] = c[2] = c[0];
      o[0] = c[2];  // RGB in the file, BGR here.
      o[1] = c[1];
      o[2] = c[0];
    }
  }
  return out;
}

std::vector<std::uint8_t> EncodePnm(const cv::Mat& image, bool colour) {
  if (image.type() != (colour ? CV_8UC3 : CV_8UC1))
    throw InputError(std::string(colour ? "PPM" : "PGM") +
                     ": cannot write an image of OpenCV type " + std::to_string(image.type()) +
                     " (accepted: " + (colour ? "8-bit BGR)" : "8-bit grey)"));
  const std::string header = std::string(colour ? "P6\n" : "P5\n") + std::to_string(image.cols) +
                             " " + std::to_string(image.rows) + "\n255\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  for (int y = 0; y < image.rows; ++y) {
    const std::uint8_t* p = image.ptr(y);
    if (!colour) {
      out.insert(out.end(), p, p + image.cols);
      continue;
    }
    for (int x = 0; x < image.cols; ++x, p += 3) {
      out.push_back(p[2]);
      out.push_back(p[1]);
      out.push_back(p[0]);
    }
  }
  return out;
}

}  // namespace

cv::Mat DecodeImageBgr(const void* data, std::size_t size) {
  const auto* b = static_cast<const std::uint8_t*>(data);
  if (size >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) return DecodePng(b, size);
  if (size >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return DecodeJpeg(b, size);
  if (size >= 2 && b[0] == 'P') return DecodePnm(b, size);
  return {};
}

std::vector<std::uint8_t> EncodeImageFile(const cv::Mat& image, const std::string& extension) {
  if (image.empty()) throw InputError("cannot write an empty image");
  const std::string ext = AsciiLower(extension);
  if (ext == ".png") return EncodePng(image);
  if (ext == ".jpg" || ext == ".jpeg") return EncodeJpeg(image);
  if (ext == ".pgm") return EncodePnm(image, false);
  if (ext == ".ppm") return EncodePnm(image, true);
  throw InputError("cannot write an image file with extension \"" + extension +
                   "\" (accepted: .png, .jpg, .jpeg, .pgm, .ppm)");
}

}  // namespace sv::codec
