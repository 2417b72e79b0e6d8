// VideoWriter (H.264 through libavcodec, MP4 through libavformat) and the
// encoder's options, on Debian 12's FFmpeg 5.1.
#include "video/video_io.h"

#include "internal/libav.h"

#include "util/option_names.h"
#include "util/error.h"
#include "util/file.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/dict.h>
#include <libavutil/display.h>
#include <libavutil/error.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/mathematics.h>
#include <libavutil/pixdesc.h>
#include <libavutil/rational.h>
#include <libswscale/swscale.h>
}

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstring>
#include <deque>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <system_error>

#include <poll.h>
#include <unistd.h>

namespace plcr {

using namespace libav_internal;

namespace {

namespace fs = std::filesystem;

// 25 -> 25/1, 29.97 -> 30000/1001, 12.5 -> 25/2.
AVRational FpsToRational(double fps) {
  const double whole = std::round(fps);
  if (whole >= 1 && std::abs(fps - whole) < 1e-6 * fps) return AVRational{static_cast<int>(whole), 1};
  const double ntsc = std::round(fps * 1.001);
  if (ntsc >= 1 && std::abs(fps - ntsc * 1000.0 / 1001.0) < 5e-5 * fps)
    return AVRational{static_cast<int>(ntsc) * 1000, 1001};
  return av_d2q(fps, 100000);
}

constexpr std::array<const char*, 10> kX264Presets = {"ultrafast", "superfast", "veryfast", "faster",   "fast",
                                                      "medium",    "slow",      "slower",   "veryslow", "placebo"};

}  // namespace

// ---------------------------------------------------------------------------
// EncoderOptions

bool EncoderOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (crf < 0 || crf > 51) return fail(fmt::format("crf must be in [0, 51], got {}", crf));
  if (threads < 0 || threads > 1024) return fail(fmt::format("encoder threads must be in [0, 1024], got {}", threads));
  if (std::find_if(kX264Presets.begin(), kX264Presets.end(), [&](const char* p) { return preset == p; }) ==
      kX264Presets.end())
    return fail(
        "preset must be one of ultrafast, superfast, veryfast, faster, fast, medium, slow, slower, "
        "veryslow, placebo; got '" +
        preset + "'");
  return true;
}

// ---------------------------------------------------------------------------
// VideoWriter

// The encoder's time base is 1/(kTicksPerFrame fps): a frame of a
// variable-frame-rate source keeps its own time to a thousandth of a frame.
constexpr int kTicksPerFrame = 1000;

struct VideoWriter::Impl {
  std::string path;
  std::string part_path;
  int input_width = 0, input_height = 0;
  int width = 0, height = 0;  // encoded (even)
  AVRational fps{0, 1};
  AVFormatContext* format = nullptr;
  AVCodecContext* encoder = nullptr;
  AVStream* stream = nullptr;
  AVFrame* yuv = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  // BGR rows at the encoded size with an aligned stride (and a spare row):
  // used when padding, and for widths that are not a multiple of 16, where
  // swscale's SIMD code may read a few bytes past a packed row.
  bool staged = false;
  int staging_stride = 0;
  std::vector<uint8_t> staging;
  int64_t frames_written = 0;
  int64_t last_pts = -1;
  bool file_open = false;  // oc->pb is open
  bool closed = false;
  bool failed = false;  // a write failed: the file cannot be finished

  ~Impl() { FreeAll(); }

  void FreeAll() {
    sws_freeContext(sws);
    sws = nullptr;
    av_frame_free(&yuv);
    av_packet_free(&packet);
    avcodec_free_context(&encoder);
    if (format != nullptr) {
      if (file_open) avio_closep(&format->pb);
      file_open = false;
      avformat_free_context(format);
      format = nullptr;
    }
  }

  void RemovePart() { RemoveTemporaryFile(part_path); }

  [[noreturn]] void Fail(const std::string& what) {
    failed = true;
    throw OutputError(path, what);
  }

  // Moves every packet the encoder has ready into the file.
  void DrainPackets() {
    while (true) {
      int r = avcodec_receive_packet(encoder, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) Fail("encoding failed: " + AvError(r));
      // A frame lasts 1/fps (kTicksPerFrame ticks) unless the next one comes
      // sooner or later (the muxer takes the timestamps' differences); without
      // a duration the last frame has none and the frame rate reads back wrong.
      if (packet->duration <= 0) packet->duration = kTicksPerFrame;
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      r = av_interleaved_write_frame(format, packet);  // takes the packet's reference
      if (r < 0) Fail("writing " + part_path + " failed: " + AvError(r));
    }
  }

  void Finish() {
    if (closed) return;
    closed = true;
    if (failed) {
      FreeAll();
      RemovePart();
      throw OutputError(path, "not written: writing it failed before (its temporary file is removed)");
    }
    try {
      int r = avcodec_send_frame(encoder, nullptr);
      if (r < 0 && r != AVERROR_EOF) Fail("flushing the encoder failed: " + AvError(r));
      DrainPackets();
      // With +faststart this rewrites the file with the moov box in front.
      r = av_write_trailer(format);
      if (r < 0) Fail("writing the trailer of " + part_path + " failed: " + AvError(r));
      r = avio_closep(&format->pb);
      file_open = false;
      if (r < 0) Fail("closing " + part_path + " failed: " + AvError(r));
    } catch (...) {
      FreeAll();
      RemovePart();
      throw;
    }
    FreeAll();
    std::error_code ec;
    fs::rename(part_path, path, ec);
    if (!ec) ForgetTemporaryFile(part_path);
    if (ec) {
      RemovePart();
      failed = true;
      throw OutputError(path, "cannot rename " + part_path + " to it: " + ec.message());
    }
  }
};

VideoWriter::VideoWriter() : impl_(std::make_unique<Impl>()) {}

VideoWriter::~VideoWriter() {
  if (!impl_ || impl_->closed) return;
  try {
    impl_->Finish();
  } catch (...) {
    // A destructor must not throw; Finish already removed the .part file.
  }
}

std::unique_ptr<VideoWriter> VideoWriter::Open(const std::string& path, int width, int height, double fps,
                                               const EncoderOptions& options) {
  QuietLibavOnce();
  std::string why;
  if (!options.Check(&why)) throw OptionError("encoder options", why);
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw OutputError(path, fmt::format("invalid frame size {}x{} (expected 1 to 16384 pixels a side)", width, height));
  if (!std::isfinite(fps) || fps <= 0 || fps > 1000)
    throw OutputError(path, fmt::format("invalid frame rate {} (expected a number in (0, 1000])", fps));
  {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw OutputError(path, "is a directory, expected a video file name");
  }

  std::unique_ptr<VideoWriter> writer(new VideoWriter());
  Impl& m = *writer->impl_;
  m.path = path;
  m.part_path = PartPath(path);
  m.input_width = width;
  m.input_height = height;
  m.width = width + (width % 2);
  m.height = height + (height % 2);
  m.fps = FpsToRational(fps);
  // Until the header is written nothing needs finishing.
  m.closed = true;

  int r = avformat_alloc_output_context2(&m.format, nullptr, "mp4", m.part_path.c_str());
  if (r < 0 || m.format == nullptr) throw OutputError(path, "cannot set up the MP4 muxer: " + AvError(r));

  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (codec == nullptr) throw OutputError(path, "the libx264 encoder is not available in this FFmpeg build");
  m.encoder = avcodec_alloc_context3(codec);
  if (m.encoder == nullptr) throw std::bad_alloc();
  AVCodecContext* enc = m.encoder;
  enc->width = m.width;
  enc->height = m.height;
  enc->pix_fmt = AV_PIX_FMT_YUV420P;
  enc->time_base = av_inv_q(av_mul_q(m.fps, AVRational{kTicksPerFrame, 1}));
  enc->framerate = m.fps;
  enc->sample_aspect_ratio = AVRational{1, 1};
  // 0: x264's own choice, as the ffmpeg CLI does (libavcodec's default is 1).
  enc->thread_count = options.threads;
  // The BGR -> YUV conversion below is BT.601, limited range: say so.
  enc->colorspace = AVCOL_SPC_SMPTE170M;
  enc->color_range = AVCOL_RANGE_MPEG;
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

  AVDictionary* codec_options = nullptr;
  av_dict_set(&codec_options, "preset", options.preset.c_str(), 0);
  av_dict_set(&codec_options, "crf", std::to_string(options.crf).c_str(), 0);
  r = avcodec_open2(enc, codec, &codec_options);
  av_dict_free(&codec_options);
  if (r < 0) throw OutputError(path, "cannot open the libx264 encoder: " + AvError(r));

  m.stream = avformat_new_stream(m.format, nullptr);
  if (m.stream == nullptr) throw std::bad_alloc();
  m.stream->time_base = enc->time_base;
  m.stream->avg_frame_rate = m.fps;
  m.stream->r_frame_rate = m.fps;
  r = avcodec_parameters_from_context(m.stream->codecpar, enc);
  if (r < 0) throw OutputError(path, "cannot set the stream parameters: " + AvError(r));

  CreateTemporaryFile(m.part_path,
                      [&] { return (r = avio_open(&m.format->pb, m.part_path.c_str(), AVIO_FLAG_WRITE)) >= 0; });
  if (r < 0) throw OutputError(path, "cannot create " + m.part_path + ": " + AvError(r));
  m.file_open = true;

  AVDictionary* mux_options = nullptr;
  av_dict_set(&mux_options, "movflags",
              options.fragmented ? "frag_keyframe+empty_moov+default_base_moof" : "+faststart", 0);
  r = avformat_write_header(m.format, &mux_options);
  av_dict_free(&mux_options);
  if (r < 0) {
    m.FreeAll();
    m.RemovePart();
    throw OutputError(path, "cannot write the MP4 header: " + AvError(r));
  }
  m.closed = false;

  m.packet = av_packet_alloc();
  m.yuv = av_frame_alloc();
  if (m.packet == nullptr || m.yuv == nullptr) throw std::bad_alloc();
  m.yuv->format = AV_PIX_FMT_YUV420P;
  m.yuv->width = m.width;
  m.yuv->height = m.height;
  r = av_frame_get_buffer(m.yuv, 0);
  if (r < 0) throw std::bad_alloc();
  m.sws = sws_getContext(m.width, m.height, AV_PIX_FMT_BGR24, m.width, m.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                         nullptr, nullptr, nullptr);
  if (m.sws == nullptr) throw OutputError(path, "cannot set up the BGR24 to yuv420p conversion");
  const int* coefficients = sws_getCoefficients(SWS_CS_ITU601);
  sws_setColorspaceDetails(m.sws, coefficients, 1, coefficients, 0, 0, 1 << 16, 1 << 16);
  m.staged = m.width != m.input_width || m.height != m.input_height || m.width % 16 != 0;
  if (m.staged) {
    m.staging_stride = FFALIGN(3 * FFALIGN(m.width, 16), 64);
    m.staging.assign(static_cast<size_t>(m.staging_stride) * (m.height + 1), 0);
  }
  return writer;
}

void VideoWriter::Write(const Image& frame) { Write(frame, -1); }

void VideoWriter::Write(const Image& frame, double time_seconds) {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error("VideoWriter::Write after Close (" + m.path + ")");
  if (frame.width != m.input_width || frame.height != m.input_height ||
      frame.bgr.size() != static_cast<size_t>(m.input_width) * m.input_height * 3)
    throw std::invalid_argument(
        fmt::format("VideoWriter::Write: frame is {}x{} ({} bytes), the writer of {} takes {}x{}", frame.width,
                    frame.height, frame.bgr.size(), m.path, m.input_width, m.input_height));
  if (m.failed) m.Fail("an earlier write failed");

  const uint8_t* source = frame.bgr.data();
  int source_stride = 3 * m.width;
  if (m.staged) {
    // Copy into the aligned staging rows, repeating the last column and the
    // last row into the padding (if any).
    const size_t in_row = static_cast<size_t>(m.input_width) * 3;
    for (int y = 0; y < m.height; ++y) {
      const uint8_t* src = frame.bgr.data() + static_cast<size_t>(std::min(y, m.input_height - 1)) * in_row;
      uint8_t* dst = m.staging.data() + static_cast<size_t>(y) * m.staging_stride;
      std::memcpy(dst, src, in_row);
      if (m.width != m.input_width) std::memcpy(dst + in_row, src + in_row - 3, 3);
    }
    source = m.staging.data();
    source_stride = m.staging_stride;
  }
  int r = av_frame_make_writable(m.yuv);
  if (r < 0) m.Fail("cannot get a frame buffer: " + AvError(r));
  const uint8_t* src_planes[4] = {source, nullptr, nullptr, nullptr};
  const int src_stride[4] = {source_stride, 0, 0, 0};
  sws_scale(m.sws, src_planes, src_stride, 0, m.height, m.yuv->data, m.yuv->linesize);
  int64_t pts = m.frames_written * kTicksPerFrame;
  if (time_seconds >= 0 && std::isfinite(time_seconds))
    pts = std::llround(time_seconds * av_q2d(av_inv_q(m.encoder->time_base)));
  if (pts <= m.last_pts) pts = m.last_pts + 1;
  m.last_pts = pts;
  m.yuv->pts = pts;
  r = avcodec_send_frame(m.encoder, m.yuv);
  if (r < 0) m.Fail(fmt::format("encoding frame {} failed: {}", m.frames_written, AvError(r)));
  m.DrainPackets();
  ++m.frames_written;
}

void VideoWriter::Close() { impl_->Finish(); }

void VideoWriter::Discard() {
  if (impl_->closed) return;
  impl_->closed = true;
  impl_->FreeAll();
  impl_->RemovePart();
}
int64_t VideoWriter::frames_written() const { return impl_->frames_written; }
int VideoWriter::width() const { return impl_->width; }
int VideoWriter::height() const { return impl_->height; }
int VideoWriter::input_width() const { return impl_->input_width; }
int VideoWriter::input_height() const { return impl_->input_height; }
int VideoWriter::fps_numerator() const { return impl_->fps.num; }
int VideoWriter::fps_denominator() const { return impl_->fps.den; }

}  // namespace plcr
