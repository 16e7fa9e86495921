#include "core/movie/mp4.h"

#include <fstream>
#include <mutex>
#include <stdexcept>

#include "core/util/error.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace sv::movie {
namespace {

std::string AvError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

void Check(int code, const std::string& what) {
  if (code < 0) throw std::runtime_error("MP4 " + what + ": " + AvError(code));
}

// Top-level MP4 boxes in file order: is "moov" before "mdat"?
bool MoovBeforeMdat(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t offset = 0;
  const std::uint64_t size = std::filesystem::file_size(path);
  while (offset + 8 <= size) {
    unsigned char h[16];
    in.seekg(std::streamoff(offset));
    if (!in.read(reinterpret_cast<char*>(h), 8)) return false;
    std::uint64_t box = (std::uint64_t(h[0]) << 24) | (std::uint64_t(h[1]) << 16) |
                        (std::uint64_t(h[2]) << 8) | std::uint64_t(h[3]);
    const std::string type(reinterpret_cast<char*>(h + 4), 4);
    if (box == 1) {
      if (!in.read(reinterpret_cast<char*>(h + 8), 8)) return false;
      box = 0;
      for (int k = 8; k < 16; ++k)
        box = (box << 8) | h[k];
    }
    if (type == "moov") return true;
    if (type == "mdat") return false;
    if (box < 8) return false;
    offset += box;
  }
  return false;
}

}  // namespace

struct Mp4Writer::Impl {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int width = 0;
  int height = 0;

  ~Impl() {
    if (sws) sws_freeContext(sws);
    if (packet) av_packet_free(&packet);
    if (frame) av_frame_free(&frame);
    if (codec) avcodec_free_context(&codec);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }

  // Sends `f` (null: flush) and writes every packet the encoder returns.
  void Encode(AVFrame* f) {
    Check(avcodec_send_frame(codec, f), "encode");
    for (;;) {
      const int r = avcodec_receive_packet(codec, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      Check(r, "encode");
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      Check(av_interleaved_write_frame(format, packet), "write");
    }
  }
};

Mp4Writer::Mp4Writer(const std::filesystem::path& path, int width, int height,
                     const Mp4Options& options)
    : impl_(std::make_unique<Impl>()), path_(path) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192 || width % 2 || height % 2)
    throw InputError("movie size " + std::to_string(width) + "x" + std::to_string(height) +
                         ": width and height must be even (H.264 4:2:0) and in 16..8192",
                     width % 2 ? "width" : "height");
  if (!(options.fps > 0 && options.fps <= 240))
    throw InputError("fps " + FormatValue(options.fps) + " is not in (0, 240]", "fps");
  if (options.crf < 0 || options.crf > 51)
    throw InputError("crf " + std::to_string(options.crf) + " is not in 0..51", "crf");
  // libx264 and the muxer log their statistics at info level to stderr on every movie: a
  // server's log and a progress bar would drown in them; errors still come through.
  static std::once_flag quiet;
  std::call_once(quiet, [] {
    if (av_log_get_level() > AV_LOG_ERROR) av_log_set_level(AV_LOG_ERROR);
  });
  Impl& m = *impl_;
  m.width = width;
  m.height = height;
  Check(avformat_alloc_output_context2(&m.format, nullptr, "mp4", path.c_str()), "muxer");
  const AVCodec* encoder = avcodec_find_encoder_by_name("libx264");
  if (!encoder) encoder = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!encoder)
    throw std::runtime_error(
        "MP4: this FFmpeg has no H.264 encoder (Debian's libavcodec has libx264)");
  m.stream = avformat_new_stream(m.format, nullptr);
  m.codec = avcodec_alloc_context3(encoder);
  if (!m.stream || !m.codec) throw std::runtime_error("MP4: out of memory");
  const AVRational rate = av_d2q(options.fps, 100000);
  m.codec->width = width;
  m.codec->height = height;
  m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
  m.codec->framerate = rate;
  m.codec->time_base = av_inv_q(rate);
  m.codec->gop_size = std::max(1, int(2 * options.fps));  // A keyframe every 2 s: seekable.
  m.codec->color_range = AVCOL_RANGE_MPEG;
  m.codec->colorspace = AVCOL_SPC_BT709;
  m.codec->color_primaries = AVCOL_PRI_BT709;
  m.codec->color_trc = AVCOL_TRC_BT709;
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(m.codec->priv_data, "preset", options.preset.c_str(), 0);
  av_opt_set(m.codec->priv_data, "crf", std::to_string(options.crf).c_str(), 0);
  Check(avcodec_open2(m.codec, encoder, nullptr), "encoder");
  Check(avcodec_parameters_from_context(m.stream->codecpar, m.codec), "stream");
  m.stream->time_base = m.codec->time_base;
  m.stream->avg_frame_rate = rate;
  Check(avio_open(&m.format->pb, path.c_str(), AVIO_FLAG_WRITE), "open " + path.string());
  AVDictionary* opts = nullptr;
  av_dict_set(&opts, "movflags", "+faststart", 0);
  const int header = avformat_write_header(m.format, &opts);
  av_dict_free(&opts);
  Check(header, "header");
  m.frame = av_frame_alloc();
  m.packet = av_packet_alloc();
  if (!m.frame || !m.packet) throw std::runtime_error("MP4: out of memory");
  m.frame->format = AV_PIX_FMT_YUV420P;
  m.frame->width = width;
  m.frame->height = height;
  Check(av_frame_get_buffer(m.frame, 0), "frame");
  m.sws = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P,
                         SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (!m.sws) throw std::runtime_error("MP4: no BGR -> YUV 4:2:0 converter");
  // BT.709, limited range, to match what the stream says.
  sws_setColorspaceDetails(m.sws, sws_getCoefficients(SWS_CS_ITU709), 0,
                           sws_getCoefficients(SWS_CS_ITU709), 0, 0, 1 << 16, 1 << 16);
}

Mp4Writer::~Mp4Writer() {
  const bool remove = !finished_;
  impl_.reset();  // Closes the file first.
  if (remove) {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
}

void Mp4Writer::Write(const cv::Mat& bgr) {
  Impl& m = *impl_;
  if (finished_) throw std::logic_error("Mp4Writer::Write after Finish");
  if (bgr.type() != CV_8UC3 || bgr.cols != m.width || bgr.rows != m.height)
    throw std::invalid_argument("Mp4Writer::Write: expected a " + std::to_string(m.width) + "x" +
                                std::to_string(m.height) + " BGR image");
  Check(av_frame_make_writable(m.frame), "frame");
  const cv::Mat src = bgr.isContinuous() ? bgr : bgr.clone();
  const std::uint8_t* planes[1] = {src.data};
  const int strides[1] = {int(src.step)};
  sws_scale(m.sws, planes, strides, 0, m.height, m.frame->data, m.frame->linesize);
  m.frame->pts = frames_++;
  m.Encode(m.frame);
}

void Mp4Writer::Finish() {
  if (finished_) return;
  Impl& m = *impl_;
  m.Encode(nullptr);
  Check(av_write_trailer(m.format), "trailer");  // Moves the index to the front (faststart).
  Check(avio_closep(&m.format->pb), "close");
  finished_ = true;
}

VideoInfo ProbeVideo(const std::filesystem::path& path) {
  VideoInfo info;
  AVFormatContext* format = nullptr;
  Check(avformat_open_input(&format, path.c_str(), nullptr, nullptr), "open " + path.string());
  struct Closer {
    AVFormatContext** f;
    AVCodecContext* c = nullptr;
    AVPacket* p = nullptr;
    AVFrame* fr = nullptr;
    ~Closer() {
      if (fr) av_frame_free(&fr);
      if (p) av_packet_free(&p);
      if (c) avcodec_free_context(&c);
      avformat_close_input(f);
    }
  } closer{&format};
  Check(avformat_find_stream_info(format, nullptr), "stream info");
  const AVCodec* decoder = nullptr;
  const int s = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  Check(s, "video stream");
  AVStream* stream = format->streams[s];
  info.container = format->iformat->name;
  info.codec = avcodec_get_name(stream->codecpar->codec_id);
  if (const char* p = avcodec_profile_name(stream->codecpar->codec_id, stream->codecpar->profile))
    info.profile = p;
  if (const char* p = av_get_pix_fmt_name(AVPixelFormat(stream->codecpar->format)))
    info.pixel_format = p;
  info.width = stream->codecpar->width;
  info.height = stream->codecpar->height;
  if (format->duration > 0) info.duration_s = double(format->duration) / AV_TIME_BASE;
  if (stream->avg_frame_rate.den) info.fps = av_q2d(stream->avg_frame_rate);
  closer.c = avcodec_alloc_context3(decoder);
  Check(avcodec_parameters_to_context(closer.c, stream->codecpar), "decoder");
  Check(avcodec_open2(closer.c, decoder, nullptr), "decoder");
  closer.p = av_packet_alloc();
  closer.fr = av_frame_alloc();
  const auto drain = [&] {
    for (;;) {
      const int r = avcodec_receive_frame(closer.c, closer.fr);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      Check(r, "decode");
      ++info.frames;
    }
  };
  while (av_read_frame(format, closer.p) >= 0) {
    if (closer.p->stream_index == s) {
      Check(avcodec_send_packet(closer.c, closer.p), "decode");
      drain();
    }
    av_packet_unref(closer.p);
  }
  Check(avcodec_send_packet(closer.c, nullptr), "decode");
  drain();
  info.faststart = MoovBeforeMdat(path);
  return info;
}

}  // namespace sv::movie
