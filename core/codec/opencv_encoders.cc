#include "core/codec/opencv_encoders.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

namespace sv::codec {
namespace {

std::vector<std::uint8_t> EncodeWithOpenCv(const cv::Mat& image, const char* ext,
                                           const std::vector<int>& params) {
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
