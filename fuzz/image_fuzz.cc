// Fuzz target: image decoding of untrusted bytes (core/codec DecodeImageBgr through
// core/photos DecodePhoto: the body of POST /v1/scenes/{name}/seeds with a photo, the files of
// `sparseview import photos`; EXIF orientation; scene_io ReadImageSize, which reads only the
// header of a scene's images). PNG, JPEG and PGM/PPM; a 4-megapixel limit as a small service
// would set.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/codec/image_file.h"
#include "core/photos/photo_io.h"
#include "core/scene/scene_io.h"
#include "core/util/error.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(sv::fuzz::AsText(data, size));
  (void)sv::photos::ExifOrientation(bytes);
  try {
    const sv::photos::Photo photo = sv::photos::DecodePhoto(bytes, "photo", 4 << 20);
    if (photo.bgr.empty() || photo.bgr.type() != CV_8UC3) __builtin_trap();
  } catch (const sv::InputError& e) {
    sv::fuzz::Refused(e);
  }
  // The scene loader's path: the size from the header (ReadImageSize), the limit, then the
  // decoder.
  const auto file = sv::fuzz::ScratchDir() / "image";
  sv::fuzz::WriteBytes(file, bytes);
  int w = 0, h = 0;
  if (!sv::ReadImageSize(file, &w, &h) || w <= 0 || h <= 0) return 0;
  if (static_cast<long long>(w) * h > (4 << 20)) return 0;
  const cv::Mat img = sv::codec::DecodeImageBgr(bytes.data(), bytes.size());
  if (!img.empty() && img.type() != CV_8UC3) __builtin_trap();
  return 0;
}
