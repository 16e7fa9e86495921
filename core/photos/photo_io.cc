#include "core/photos/photo_io.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/codec/image_file.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "core/util/fs.h"
#include "core/util/strings.h"

namespace sv::photos {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kExtensions[] = {".jpg", ".jpeg", ".png", ".pgm", ".ppm"};

}  // namespace

std::vector<fs::path> ListPhotos(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string() + ": not a directory (expected a directory of photos: " +
                     "*.jpg, *.jpeg, *.png, *.pgm or *.ppm)");
  std::vector<fs::path> files;
  fs::directory_iterator it(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot list the directory: " + ec.message());
  for (const auto& entry : it) {
    std::error_code ec2;
    if (!entry.is_regular_file(ec2)) continue;
    const std::string ext = AsciiLower(entry.path().extension().string());
    if (std::find(std::begin(kExtensions), std::end(kExtensions), ext) != std::end(kExtensions))
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  return files;
}

int ExifOrientation(const std::string& bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  if (n < 4 || b[0] != 0xFF || b[1] != 0xD8) return 1;
  size_t pos = 2;
  // Markers up to the first scan; APP1 "Exif\0\0" holds a TIFF structure.
  while (pos + 4 <= n && b[pos] == 0xFF) {
    const unsigned marker = b[pos + 1];
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      pos += 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) break;
    const size_t len = (size_t(b[pos + 2]) << 8) | b[pos + 3];
    if (len < 2 || pos + 2 + len > n) break;
    const size_t seg = pos + 4, seg_end = pos + 2 + len;
    if (marker == 0xE1 && seg + 14 <= seg_end && std::equal(b + seg, b + seg + 6, "Exif\0\0")) {
      const size_t tiff = seg + 6;
      const bool le = b[tiff] == 'I' && b[tiff + 1] == 'I';
      const bool be = b[tiff] == 'M' && b[tiff + 1] == 'M';
      if (!le && !be) return 1;
      const auto u16 = [&](size_t at) -> std::uint32_t {
        return le ? b[at] | (b[at + 1] << 8) : (b[at] << 8) | b[at + 1];
      };
      const auto u32 = [&](size_t at) -> std::uint32_t {
        return le ? u16(at) | (u16(at + 2) << 16) : (u16(at) << 16) | u16(at + 2);
      };
      if (u16(tiff + 2) != 42) return 1;
      const size_t ifd = tiff + u32(tiff + 4);
      if (ifd < tiff || ifd + 2 > seg_end) return 1;
      const size_t count = u16(ifd);
      for (size_t k = 0; k < count; ++k) {
        const size_t e = ifd + 2 + 12 * k;
        if (e + 12 > seg_end) return 1;
        if (u16(e) != 0x0112) continue;
        if (u16(e + 2) != 3 || u32(e + 4) != 1) return 1;  // SHORT, one value.
        const std::uint32_t o = u16(e + 8);
        return o >= 1 && o <= 8 ? int(o) : 1;
      }
      return 1;
    }
    pos = seg_end;
  }
  return 1;
}

Photo DecodePhoto(const std::string& bytes, const std::string& name, long long max_pixels) {
  int w = 0, h = 0;
  if (!ImageSizeFromBytes(bytes, &w, &h))
    throw InputError(name +
                     ": not a JPEG, PNG or PGM/PPM image (accepted formats; the content decides, "
                     "not the extension)");
  if (w <= 0 || h <= 0)
    throw InputError(name + ": the header declares an empty " + std::to_string(w) + "x" +
                     std::to_string(h) + " image");
  if (static_cast<long long>(w) * h > max_pixels)
    throw InputError(name + ": " + std::to_string(w) + "x" + std::to_string(h) +
                     " pixels is more than the limit of " + std::to_string(max_pixels));
  const bool jpeg = bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFF &&
                    static_cast<unsigned char>(bytes[1]) == 0xD8;
  if (jpeg && !JpegLooksComplete(bytes))
    throw InputError(name +
                     ": truncated or corrupt JPEG (no end-of-image marker after the last scan)");
  Photo p;
  p.exif_orientation = jpeg ? ExifOrientation(bytes) : 1;
  // The scene loader's decoder (core/codec/image_file.h, no OpenCV imgcodecs), which turns a
  // JPEG upright by its EXIF orientation itself: the photo is then pixel for pixel what a scene
  // that stores the file shows.
  p.bgr = codec::DecodeImageBgr(bytes.data(), bytes.size());
  if (p.bgr.empty()) throw InputError(name + ": cannot be decoded (corrupt or truncated image)");
  const bool turned = p.exif_orientation >= 5;  // 5-8 swap width and height.
  const int uw = turned ? h : w, uh = turned ? w : h;
  if (p.bgr.cols != uw || p.bgr.rows != uh)
    throw InputError(
        name + ": the header says " + std::to_string(w) + "x" + std::to_string(h) +
        (turned ? " (turned upright: " + std::to_string(uw) + "x" + std::to_string(uh) + ")"
                : std::string()) +
        " but it decodes to " + std::to_string(p.bgr.cols) + "x" + std::to_string(p.bgr.rows));
  return p;
}

Photo LoadPhoto(const fs::path& file, long long max_pixels) {
  Photo p = DecodePhoto(ReadFile(file), file.string(), max_pixels);
  p.file = file;
  return p;
}

}  // namespace sv::photos
