// Image files of scene directories without OpenCV imgcodecs (issue 18: imgcodecs pulls GDAL,
// PROJ, HDF5, poppler and more into the runtime image for three formats that libpng,
// libjpeg-turbo and a few lines of PNM parsing handle directly).
//  * DecodeImageBgr: PNG, JPEG and PGM/PPM (P2, P3, P5, P6) bytes to 8-bit BGR (CV_8UC3), as
//    cv::imdecode(IMREAD_COLOR) decodes them (the scene loader used it, and
//    tests/codec/image_file_test compares the two): grey and palette images expanded to three
//    channels, 16-bit samples reduced to their high byte, alpha dropped, CMYK JPEGs converted the
//    way OpenCV does, and a JPEG's EXIF orientation applied. PNM samples with a maxval other than
//    255 are scaled to 0..255.
//  * EncodeImageFile: PNG (8-bit grey, BGR, BGRA; 16-bit grey), JPEG (8-bit grey or BGR, quality
//    95 like cv::imencode's default), PGM (8-bit grey) and PPM (8-bit BGR) bytes for a file name's
//    extension: the scene writer's and the synthetic generator's images.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace sv::codec {

// Empty when the bytes are not a complete image of an accepted format (corrupt or truncated).
cv::Mat DecodeImageBgr(const void* data, std::size_t size);

// The encoded file for `extension` (".png", ".jpg", ".jpeg", ".pgm", ".ppm"; case-insensitive).
// Throws sv::InputError naming the extension or the image type when they do not fit.
std::vector<std::uint8_t> EncodeImageFile(const cv::Mat& image, const std::string& extension);

}  // namespace sv::codec
