#include "core/codec/opencv_encoders.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

namespace sv::codec {
namespace {

std::vector<std::uint8_t> EncodeWithOpenCv(const cv::Mat& image, const char* ext, int level) {
  std::vector<int> params;
  if (level >= 0)
    params = {std::string(ext) == ".png" ? cv::IMWRITE_PNG_COMPRESSION : cv::IMWRITE_JPEG_QUALITY,
              level};
  std::vector<std::uint8_t> out;
  if (!cv::imencode(ext, image, out, params))
    throw std::runtime_error(std::string("cv::imencode(") + ext + ") failed");
  return out;
}

}  // namespace

void RegisterOpenCvEncoders() {
  detail::SetOpenCvEncoder(&EncodeWithOpenCv);
}

}  // namespace sv::codec
