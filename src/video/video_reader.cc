// VideoReader on libavformat, libavcodec (send/receive API), libswscale and
// libavutil, as packaged in Debian 12 (FFmpeg 5.1).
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

// The clockwise turn the stream's display matrix asks for: 0, 90, 180, 270.
// Throws (via fail) for a mirrored, skewed or odd-angle matrix.
template <typename Fail>
int DisplayRotation(const AVStream* stream, const Fail& fail) {
  size_t size = 0;
  const uint8_t* data = av_stream_get_side_data(stream, AV_PKT_DATA_DISPLAYMATRIX, &size);
  if (data == nullptr || size < 9 * sizeof(int32_t)) return 0;
  int32_t matrix[9];
  std::memcpy(matrix, data, sizeof matrix);
  const double determinant = static_cast<double>(matrix[0]) * matrix[4] - static_cast<double>(matrix[1]) * matrix[3];
  if (determinant < 0)
    fail(
        "its display matrix mirrors the picture, which plcr does not apply: remove it (ffmpeg -i IN -c copy "
        "-metadata:s:v:0 rotate=0 OUT) and give keypoints of the stored picture");
  const double counterclockwise = av_display_rotation_get(matrix);
  if (!std::isfinite(counterclockwise)) fail("its display matrix is degenerate");
  double clockwise = std::fmod(-counterclockwise, 360.0);
  if (clockwise < 0) clockwise += 360;
  const int turn = static_cast<int>(std::lround(clockwise / 90)) * 90 % 360;
  const double off = std::abs(std::remainder(clockwise - turn, 360.0));
  if (off > 1)
    fail(fmt::format("its display matrix turns the picture by {:.1f} degrees; plcr applies multiples of 90 only",
                     clockwise));
  return turn;
}

// out = in turned clockwise by degrees (90, 180 or 270).
void TurnImage(const Image& in, int degrees, Image* out) {
  const int w = in.width, h = in.height;
  const bool swap = degrees != 180;
  out->width = swap ? h : w;
  out->height = swap ? w : h;
  out->bgr.resize(in.bgr.size());
  for (int yo = 0; yo < out->height; ++yo) {
    uint8_t* dst = out->row(yo);
    for (int xo = 0; xo < out->width; ++xo) {
      int x = 0, y = 0;
      if (degrees == 90)
        x = yo, y = h - 1 - xo;
      else if (degrees == 180)
        x = w - 1 - xo, y = h - 1 - yo;
      else
        x = w - 1 - yo, y = xo;
      const uint8_t* src = in.row(y) + 3 * x;
      dst[3 * xo] = src[0];
      dst[3 * xo + 1] = src[1];
      dst[3 * xo + 2] = src[2];
    }
  }
}

// yuvj* formats are full range even when the frame does not say so.
bool IsFullRange(const AVFrame* frame) {
  if (frame->color_range == AVCOL_RANGE_JPEG) return true;
  switch (frame->format) {
    case AV_PIX_FMT_YUVJ420P:
    case AV_PIX_FMT_YUVJ422P:
    case AV_PIX_FMT_YUVJ444P:
    case AV_PIX_FMT_YUVJ440P:
    case AV_PIX_FMT_YUVJ411P: return true;
    default: return false;
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// VideoReader

bool IsVideoPipeOrUrl(const std::string& path) {
  return path == "-" || path.find("://") != std::string::npos || path.rfind("pipe:", 0) == 0;
}

namespace {

using Clock = std::chrono::steady_clock;

// How long one wait on a pipe lasts at most: the cancel token is looked at between two.
constexpr int kPipeWaitSliceMs = 50;

// The file descriptor of "-" (0) or "pipe:N", -1 for anything else.
int PipeDescriptor(const std::string& path) {
  if (path == "-") return 0;
  if (path.rfind("pipe:", 0) != 0) return -1;
  const std::string digits = path.substr(5);
  if (digits.empty()) return 0;  // FFmpeg's "pipe:" is stdin too
  if (digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoi(digits);
}

}  // namespace

struct VideoReader::Impl {
  std::string path;
  AVFormatContext* format = nullptr;
  // Reads that wait (VideoReadOptions): a pipe through our own AVIOContext
  // (poll in slices), a URL through libav's interrupt callback.
  VideoReadOptions options;
  bool timeout_applies = false;  // a pipe or URL
  int pipe_fd = -1;
  AVIOContext* pipe_io = nullptr;
  Clock::time_point last_data = Clock::now();
  bool timed_out = false, cancelled = false;
  AVCodecContext* decoder = nullptr;
  SwsContext* sws = nullptr;
  AVPacket* packet = nullptr;
  AVPacket* lookahead = nullptr;  // the packet after a damaged one
  bool have_lookahead = false;
  int64_t damaged_packets = 0;  // marked corrupt by the demuxer, decoded all the same
  AVFrame* frame = nullptr;
  int stream_index = -1;
  VideoInfo info;
  int64_t frames_read = 0;
  bool flushing = false;  // the null packet was sent
  bool finished = false;  // the decoder said AVERROR_EOF
  bool truncated = false;
  // What sws was set up for.
  int sws_width = 0, sws_height = 0, sws_format = -1, sws_full_range = -1;
  std::vector<uint8_t> staging;  // BGR rows with an aligned stride, for widths not a multiple of 16
  Image unturned;                // the coded picture, before the display matrix's turn
  // Timestamps (stream time base): the first frame's, and the last frame's time.
  int64_t first_timestamp = AV_NOPTS_VALUE;
  double time_seconds = 0;
  int64_t timestamps_backwards = 0;
  // The first frame of another coded size (a resolution change), and how many there were.
  int64_t resized_frames = 0, first_resized_frame = -1;
  int first_resized_width = 0, first_resized_height = 0;
  int64_t libav_errors_at_open = 0;

  ~Impl() {
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&packet);
    av_packet_free(&lookahead);
    avcodec_free_context(&decoder);
    avformat_close_input(&format);  // leaves a custom AVIOContext alone
    if (pipe_io) {
      av_freep(&pipe_io->buffer);
      avio_context_free(&pipe_io);
    }
  }

  // True when a waiting read must stop: the cancel token, or no data for the idle timeout.
  bool ShouldStop() {
    if (options.cancel.cancelled())
      cancelled = true;
    else if (timeout_applies && options.idle_timeout_seconds > 0 &&
             std::chrono::duration<double>(Clock::now() - last_data).count() >= options.idle_timeout_seconds)
      timed_out = true;
    return cancelled || timed_out;
  }

  static int Interrupt(void* opaque) { return static_cast<Impl*>(opaque)->ShouldStop() ? 1 : 0; }

  // The pipe's bytes for libavformat, waiting in slices (a blocking read()
  // would see neither a signal's cancel nor the timeout).
  static int ReadPipe(void* opaque, uint8_t* buffer, int size) {
    Impl& m = *static_cast<Impl*>(opaque);
    for (;;) {
      if (m.ShouldStop()) return AVERROR_EXIT;
      pollfd p{m.pipe_fd, POLLIN, 0};
      const int ready = ::poll(&p, 1, kPipeWaitSliceMs);
      if (ready < 0 && errno != EINTR) return AVERROR(errno);
      if (ready <= 0) continue;
      const ssize_t n = ::read(m.pipe_fd, buffer, static_cast<size_t>(size));
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        return AVERROR(errno);
      }
      if (n == 0) return AVERROR_EOF;
      m.last_data = Clock::now();
      return static_cast<int>(n);
    }
  }

  // The next packet of our stream into p: 0, or the demuxer's error / AVERROR_EOF.
  int ReadStreamPacket(AVPacket* p) {
    while (true) {
      if (pipe_fd < 0) last_data = Clock::now();  // a URL: the timeout counts from the read's start
      const int r = av_read_frame(format, p);
      if (r < 0) return r;
      if (p->stream_index == stream_index) return 0;
      av_packet_unref(p);
    }
  }

  // The next packet to decode into `packet`; false at the end (truncated set
  // when the file ends in a read error or a damaged last packet). A damaged
  // packet (the demuxer's corrupt flag: a cut file's last packet, or a spliced
  // transport stream's discontinuity) is decoded like ffmpeg does, unless it
  // is the last one.
  bool NextPacket() {
    if (have_lookahead) {
      av_packet_move_ref(packet, lookahead);
      have_lookahead = false;
    } else {
      const int r = ReadStreamPacket(packet);
      if (r < 0) {
        // AVERROR_EOF is the normal end; anything else (I/O error, a cut file)
        // ends early, but for a stop asked for (a cancel, the idle timeout).
        if (r != AVERROR_EOF && !cancelled && !timed_out) truncated = true;
        return false;
      }
      if (cancelled || timed_out) {  // the stop came within this packet's read: it may be cut short
        av_packet_unref(packet);
        return false;
      }
    }
    if (packet->flags & AV_PKT_FLAG_CORRUPT) {
      if (ReadStreamPacket(lookahead) < 0) {
        // The demuxer could read only part of the last packet: the file was
        // cut short (or the read was stopped: a cancel, the idle timeout).
        av_packet_unref(packet);
        if (!cancelled && !timed_out) truncated = true;
        return false;
      }
      if (cancelled || timed_out) {
        av_packet_unref(lookahead);
        av_packet_unref(packet);
        return false;
      }
      have_lookahead = true;
      ++damaged_packets;
    }
    return true;
  }

  // The decoder's own first error line (if it logged one since Open) is added: it says what was wrong.
  // VideoReader::Open's phases: the container (and its header), the decoder, the stream's info.
  void OpenContainer();
  void OpenDecoder(int threads);
  void ReadInfo();
  // Fails with the cancel's or the timeout's reason when one stopped the read.
  void FailIfStopped(const char* while_doing) const;

  [[noreturn]] void Fail(const std::string& what) const {
    const std::string libav = FirstLibavErrorAfter(libav_errors_at_open);
    throw InputError(path, libav.empty() ? what : what + " (" + libav + ")");
  }

  void StartFlush() {
    flushing = true;
    const int r = avcodec_send_packet(decoder, nullptr);
    if (r < 0 && r != AVERROR_EOF)
      Fail(fmt::format("flushing the decoder after frame {}: {}", frames_read, AvError(r)));
  }

  // The frame's presentation time, from its timestamp where it has one.
  void UpdateTime() {
    const int64_t ts = frame->best_effort_timestamp != AV_NOPTS_VALUE ? frame->best_effort_timestamp : frame->pts;
    const double step = info.fps > 0 ? 1 / info.fps : 0;
    if (ts == AV_NOPTS_VALUE) {
      time_seconds = frames_read == 0 ? 0 : time_seconds + step;
      return;
    }
    if (first_timestamp == AV_NOPTS_VALUE) first_timestamp = ts;
    const double t = static_cast<double>(ts - first_timestamp) * av_q2d(format->streams[stream_index]->time_base);
    if (frames_read > 0 && !(t > time_seconds)) {
      ++timestamps_backwards;
      time_seconds += step;
      return;
    }
    time_seconds = t;
  }

  // The decoded frame as BGR24 at the first frame's coded size, turned by
  // the display matrix, in *out.
  void Convert(Image* out) {
    if (info.rotation_degrees == 0) {
      ConvertCoded(out);
    } else {
      ConvertCoded(&unturned);
      TurnImage(unturned, info.rotation_degrees, out);
    }
  }

  void ConvertCoded(Image* out) {
    const int w = frame->width, h = frame->height;
    // A stream whose resolution changes is scaled to the size it started with.
    const int ow = info.coded_width, oh = info.coded_height;
    if (w != ow || h != oh) {
      if (resized_frames++ == 0) {
        first_resized_frame = frames_read;
        first_resized_width = w;
        first_resized_height = h;
      }
    }
    const int full_range = IsFullRange(frame) ? 1 : 0;
    if (sws == nullptr || w != sws_width || h != sws_height || frame->format != sws_format ||
        full_range != sws_full_range) {
      sws = sws_getCachedContext(sws, w, h, static_cast<AVPixelFormat>(frame->format), ow, oh, AV_PIX_FMT_BGR24,
                                 SWS_BILINEAR, nullptr, nullptr, nullptr);
      if (sws == nullptr) {
        const char* name = av_get_pix_fmt_name(static_cast<AVPixelFormat>(frame->format));
        Fail(fmt::format("frame {}: cannot convert pixel format {} ({}x{}) to BGR24", frames_read, name ? name : "?", w,
                         h));
      }
      // BT.601 matrix whatever the stream says (as OpenCV does); the range as
      // the frame says. Fails harmlessly (returns -1) for RGB sources.
      const int* coefficients = sws_getCoefficients(SWS_CS_ITU601);
      sws_setColorspaceDetails(sws, coefficients, full_range, coefficients, 1, 0, 1 << 16, 1 << 16);
      sws_width = w;
      sws_height = h;
      sws_format = frame->format;
      sws_full_range = full_range;
    }
    out->width = ow;
    out->height = oh;
    out->bgr.resize(static_cast<size_t>(ow) * oh * 3);
    // swscale's x86 YUV -> RGB code converts a multiple of 8 pixels per row
    // and, when the stride leaves no room to round up, skips the last
    // (w % 8) pixels. A packed Image has no room, so such widths go through a
    // staging buffer with an aligned stride and are copied row by row.
    const bool staged = ow % 16 != 0;
    const int stride = staged ? FFALIGN(3 * FFALIGN(ow, 16), 64) : 3 * ow;
    if (staged) staging.resize(static_cast<size_t>(stride) * oh);
    uint8_t* dst[4] = {staged ? staging.data() : out->bgr.data(), nullptr, nullptr, nullptr};
    int dst_stride[4] = {stride, 0, 0, 0};
    const int rows = sws_scale(sws, frame->data, frame->linesize, 0, h, dst, dst_stride);
    if (rows != oh) Fail(fmt::format("frame {}: pixel conversion produced {} of {} rows", frames_read, rows, oh));
    if (staged) {
      for (int y = 0; y < oh; ++y)
        std::memcpy(out->row(y), staging.data() + static_cast<size_t>(y) * stride, static_cast<size_t>(3) * ow);
    }
  }
};

void VideoReader::Impl::FailIfStopped(const char* while_doing) const {
  if (cancelled) Fail(fmt::format("stopped (a cancel: SIGINT or SIGTERM) while {}", while_doing));
  if (timed_out)
    Fail(fmt::format("no data for {:g} s ({}) while {}", options.idle_timeout_seconds,
                     OptionName("stream.idle_timeout_seconds"), while_doing));
}

void VideoReader::Impl::OpenContainer() {
  format = avformat_alloc_context();
  if (format == nullptr) throw std::bad_alloc();
  format->interrupt_callback.callback = &Impl::Interrupt;
  format->interrupt_callback.opaque = this;
  if (pipe_fd >= 0) {
    constexpr int kPipeBufferBytes = 1 << 16;
    auto* buffer = static_cast<unsigned char*>(av_malloc(kPipeBufferBytes));
    if (buffer == nullptr) throw std::bad_alloc();
    pipe_io = avio_alloc_context(buffer, kPipeBufferBytes, 0, this, &Impl::ReadPipe, nullptr, nullptr);
    if (pipe_io == nullptr) {
      av_free(buffer);
      throw std::bad_alloc();
    }
    pipe_io->seekable = 0;
    format->pb = pipe_io;  // AVFMT_FLAG_CUSTOM_IO: avformat_close_input leaves it to us
  }
  last_data = Clock::now();
  // On failure avformat_open_input frees the context (not a custom AVIOContext).
  int r = avformat_open_input(&format, pipe_fd >= 0 ? "" : path.c_str(), nullptr, nullptr);
  if (r < 0) FailIfStopped("reading the header");
  if (r == AVERROR_EOF) Fail("the file ends before its header does (truncated?)");
  if (r < 0) Fail("not a video file FFmpeg can read (" + AvError(r) + ")");
  // An MP4 / MOV read from a pipe with its index (moov) after the media data:
  // the demuxer had to read past the samples to find it, and cannot go back.
  if (format->pb && !(format->pb->seekable & AVIO_SEEKABLE_NORMAL) && format->iformat &&
      std::string(format->iformat->name).find("mp4") != std::string::npos) {
    const int64_t position = avio_tell(format->pb);
    for (unsigned i = 0; i < format->nb_streams; ++i) {
      const AVIndexEntry* first = avformat_index_get_entry(format->streams[i], 0);
      if (first && first->pos < position)
        Fail(
            "an MP4 whose index (the moov box) is at the end cannot be read from a pipe: give the file's path "
            "as " +
            OptionName("video.video") +
            ", or move the index to the front first (ffmpeg -i IN -c copy -movflags +faststart OUT)");
    }
  }
  r = avformat_find_stream_info(format, nullptr);
  if (r < 0) FailIfStopped("reading the stream parameters");
  if (r < 0) Fail("cannot read the stream parameters (" + AvError(r) + ")");
}

void VideoReader::Impl::OpenDecoder(int threads) {
  const AVCodec* codec = nullptr;
  int r = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
  if (r == AVERROR_STREAM_NOT_FOUND) Fail("has no video stream");
  if (r == AVERROR_DECODER_NOT_FOUND || (r >= 0 && codec == nullptr)) {
    std::string name = "unknown";
    for (unsigned i = 0; i < format->nb_streams; ++i) {
      if (format->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO) {
        name = avcodec_get_name(format->streams[i]->codecpar->codec_id);
        break;
      }
    }
    Fail("unsupported video codec '" + name + "' (no decoder in this FFmpeg build)");
  }
  if (r < 0) Fail("cannot find a video stream (" + AvError(r) + ")");
  stream_index = r;
  AVStream* stream = format->streams[r];

  decoder = avcodec_alloc_context3(codec);
  if (decoder == nullptr) throw std::bad_alloc();
  r = avcodec_parameters_to_context(decoder, stream->codecpar);
  if (r < 0) Fail("cannot set up the decoder (" + AvError(r) + ")");
  decoder->thread_count = threads;  // 0: automatic; frame threads hold at most a few frames
  decoder->pkt_timebase = stream->time_base;
  r = avcodec_open2(decoder, codec, nullptr);
  if (r < 0) Fail(fmt::format("unsupported video codec '{}' ({})", codec->name, AvError(r)));
  if (stream->codecpar->width <= 0 || stream->codecpar->height <= 0)
    Fail(fmt::format("the video stream has no valid size ({}x{})", stream->codecpar->width, stream->codecpar->height));

  packet = av_packet_alloc();
  lookahead = av_packet_alloc();
  frame = av_frame_alloc();
  if (packet == nullptr || lookahead == nullptr || frame == nullptr) throw std::bad_alloc();
}

void VideoReader::Impl::ReadInfo() {
  AVStream* stream = format->streams[stream_index];
  info.coded_width = stream->codecpar->width;
  info.coded_height = stream->codecpar->height;
  info.rotation_degrees = DisplayRotation(stream, [&](const std::string& why) { Fail(why); });
  const bool turned = info.rotation_degrees == 90 || info.rotation_degrees == 270;
  info.width = turned ? info.coded_height : info.coded_width;
  info.height = turned ? info.coded_width : info.coded_height;
  AVRational rate = stream->avg_frame_rate;
  if (rate.num <= 0 || rate.den <= 0) rate = stream->r_frame_rate;
  info.fps = (rate.num > 0 && rate.den > 0) ? av_q2d(rate) : 0.0;
  // Above 1000 fps it is a time base, not a rate (a raw H.264 pipe's r_frame_rate is
  // its VUI tick rate, 30000 for x264's 30 fps): unknown.
  if (info.fps > 1000) info.fps = 0;
  info.frame_count = stream->nb_frames > 0 ? stream->nb_frames : -1;
  if (stream->duration != AV_NOPTS_VALUE && stream->duration > 0) {
    info.duration_seconds = static_cast<double>(stream->duration) * av_q2d(stream->time_base);
  } else if (format->duration != AV_NOPTS_VALUE && format->duration > 0) {
    info.duration_seconds = static_cast<double>(format->duration) / AV_TIME_BASE;
  }
  info.codec = avcodec_get_name(stream->codecpar->codec_id);
}

VideoReader::VideoReader() : impl_(std::make_unique<Impl>()) {}
VideoReader::~VideoReader() = default;

std::unique_ptr<VideoReader> VideoReader::Open(const std::string& path, int threads, const VideoReadOptions& options) {
  PLCR_CHECK_MSG(threads >= 0, "VideoReader::Open: threads must be >= 0");
  QuietLibavOnce();
  std::unique_ptr<VideoReader> reader(new VideoReader());
  Impl& m = *reader->impl_;
  m.path = path;
  m.options = options;
  m.libav_errors_at_open = LibavErrorCount();
  // "-" and "pipe:N" are read through our own AVIOContext (waits that see
  // the cancel and the timeout); a URL ("scheme://...") goes to libavformat
  // as it is, with the interrupt callback. Neither is seeked: the reader only
  // reads forward.
  const bool is_url = IsVideoPipeOrUrl(path);
  m.timeout_applies = is_url;
  m.pipe_fd = PipeDescriptor(path);
  if (!is_url) {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) throw InputError(path, "no such file (expected a video)");
    if (fs::is_directory(status)) throw InputError(path, "is a directory, expected a video file");
  }

  m.OpenContainer();
  m.OpenDecoder(threads);
  m.ReadInfo();
  return reader;
}

const VideoInfo& VideoReader::info() const { return impl_->info; }
int64_t VideoReader::frames_read() const { return impl_->frames_read; }
bool VideoReader::truncated() const { return impl_->truncated; }
bool VideoReader::timed_out() const { return impl_->timed_out; }
double VideoReader::frame_time_seconds() const { return impl_->time_seconds; }

std::vector<std::string> VideoReader::warnings() const {
  const Impl& m = *impl_;
  std::vector<std::string> out;
  if (m.resized_frames > 0)
    out.push_back(
        fmt::format("{}: the picture size changes at frame {} ({}x{} to {}x{}): {} frames scaled to the "
                    "first size",
                    m.path, m.first_resized_frame, m.info.coded_width, m.info.coded_height, m.first_resized_width,
                    m.first_resized_height, m.resized_frames));
  if (m.damaged_packets > 0)
    out.push_back(fmt::format("{}: damaged packets in the video stream (spliced or corrupt), decoded as they are: {}",
                              m.path, m.damaged_packets));
  if (m.timestamps_backwards > 0)
    out.push_back(fmt::format("{}: {} frames have a timestamp not after the previous frame's: put 1/fps after it",
                              m.path, m.timestamps_backwards));
  const int64_t errors = LibavErrorCount() - m.libav_errors_at_open;
  if (errors > 0) {
    const std::string first = FirstLibavErrorAfter(m.libav_errors_at_open);
    out.push_back(
        PrintableText(fmt::format("{}: the decoder reported {} error{}{}", m.path, errors, errors == 1 ? "" : "s",
                                  first.empty() ? "" : " (first: \"" + first + "\")")));
  }
  return out;
}

bool VideoReader::Read(Image* out) {
  Impl& m = *impl_;
  if (m.finished) return false;
  while (true) {
    int r = avcodec_receive_frame(m.decoder, m.frame);
    if (r == 0) {
      m.Convert(out);
      m.UpdateTime();
      av_frame_unref(m.frame);
      ++m.frames_read;
      return true;
    }
    if (r == AVERROR_EOF) {
      m.finished = true;
      return false;
    }
    if (r != AVERROR(EAGAIN)) m.Fail(fmt::format("decode error at frame {}: {}", m.frames_read, AvError(r)));
    if (m.flushing) {  // cannot happen with a conforming decoder; end rather than spin
      m.finished = true;
      return false;
    }
    // The decoder wants input: the next packet of our stream.
    if (!m.NextPacket()) {
      m.StartFlush();
      continue;
    }
    r = avcodec_send_packet(m.decoder, m.packet);
    av_packet_unref(m.packet);
    if (r < 0 && r != AVERROR(EAGAIN) && r != AVERROR_EOF)
      m.Fail(fmt::format("decode error at frame {}: {}", m.frames_read, AvError(r)));
  }
}

}  // namespace plcr
