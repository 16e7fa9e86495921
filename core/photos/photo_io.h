// Reading a directory of plain photographs for `sparseview import photos` (and one photo for
// `sparseview seeds --photo`): the images a scene may hold (JPEG, PNG, PGM/PPM; the content
// decides, the extension only picks the files), in file-name order with digit runs compared by
// value
// ("IMG_2" before "IMG_10"), decoded upright: the EXIF orientation tag of a JPEG (camera held
// sideways) is applied, so pixel coordinates are those of the photo as a viewer shows it.
//
// The scene keeps each photo byte for byte when it is already upright; a photo whose EXIF
// orientation turns or mirrors it is stored re-encoded, upright and lossless (PNG), so that every
// reader of the scene sees the same pixels with the same size (the scene loader compares the
// header's size with the view's).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace sv::photos {

inline constexpr int kMinPhotos = 2;
inline constexpr int kMaxPhotos = 20;

// The image files of `dir` (regular files named *.jpg, *.jpeg, *.png, *.pgm, *.ppm, any case), in
// the order above. Throws InputError when `dir` is not a readable directory.
std::vector<std::filesystem::path> ListPhotos(const std::filesystem::path& dir);

// The EXIF orientation (1..8, TIFF tag 0x0112) of a JPEG's APP1 "Exif" segment; 1 when the data
// are not a JPEG, carry no EXIF block or no orientation tag, or the block is malformed.
int ExifOrientation(const std::string& bytes);

struct Photo {
  std::filesystem::path file;
  cv::Mat bgr;               // Upright, 8-bit BGR.
  int exif_orientation = 1;  // As read from the file; 1 = stored upright.
  bool upright_as_stored() const { return exif_orientation == 1; }
};

// Decodes `file` fully (a truncated JPEG is refused, not grey-filled) and turns it upright.
// Throws InputError naming the file: unreadable, not an accepted format, above `max_pixels`, or
// corrupt.
Photo LoadPhoto(const std::filesystem::path& file, long long max_pixels = 100'000'000);

// The same from bytes already in memory (an HTTP body); `name` names it in messages.
Photo DecodePhoto(const std::string& bytes, const std::string& name,
                  long long max_pixels = 100'000'000);

}  // namespace sv::photos
