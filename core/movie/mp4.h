// H.264 in MP4 through FFmpeg's libraries (libavcodec's libx264 encoder, libavformat's mp4 muxer,
// libswscale for BGR -> YUV 4:2:0): what browsers play (Chromium decodes H.264 High profile,
// yuv420p) with the index ("moov") before the data ("faststart"), so playback starts before the
// download ends. The muxer rewrites the file to move the index, so it writes to a path, not a
// stream. Also a decoder-side probe: the frames a file really holds, decoded one by one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace sv::movie {

struct Mp4Options {
  double fps = 24.0;
  int crf = 20;  // x264 constant rate factor: 0 (lossless) .. 51; 18-23 look transparent.
  std::string preset = "veryfast";
};

// Writes a width x height movie, one BGR (CV_8UC3) frame at a time. Width and height must be even
// (4:2:0 chroma). The file is complete only after Finish(); a writer destroyed before that
// removes it (never a truncated movie). Throws std::runtime_error with FFmpeg's message on
// failure, InputError for bad sizes or options.
class Mp4Writer {
 public:
  Mp4Writer(const std::filesystem::path& path, int width, int height, const Mp4Options& options);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  void Write(const cv::Mat& bgr);
  void Finish();
  int frames() const { return frames_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
  int frames_ = 0;
  bool finished_ = false;
};

struct VideoInfo {
  std::string container;  // "mov,mp4,m4a,3gp,3g2,mj2"
  std::string codec;      // "h264"
  std::string profile;    // "High", ...
  std::string pixel_format;
  int width = 0;
  int height = 0;
  int frames = 0;  // decoded
  double duration_s = 0.0;
  double fps = 0.0;
  bool faststart = false;  // "moov" before "mdat"
};

// Opens and decodes every frame of a video file; std::runtime_error when it cannot.
VideoInfo ProbeVideo(const std::filesystem::path& path);

}  // namespace sv::movie
