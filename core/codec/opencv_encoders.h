// EncodeImage's CodecLibrary::kOpenCv (cv::imencode), kept in its own unit so that a program
// links OpenCV imgcodecs - and the runtime packages it drags in (GDAL, PROJ, HDF5, poppler...) -
// only when it asks for it: the benchmark and the tests that compare the two libraries call
// RegisterOpenCvEncoders() once; the sparseview binary never does, and EncodeImage answers
// kOpenCv there with an InputError.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace sv::codec {

void RegisterOpenCvEncoders();

namespace detail {
// `level`: the JPEG quality for ".jpg", the zlib level for ".png"; -1: OpenCV's default.
using OpenCvEncodeFn = std::vector<std::uint8_t> (*)(const cv::Mat& image, const char* ext,
                                                     int level);
void SetOpenCvEncoder(OpenCvEncodeFn encode);  // Defined in codec.cc.
}  // namespace detail

}  // namespace sv::codec
