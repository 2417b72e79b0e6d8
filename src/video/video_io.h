// Video decoding and encoding on libavformat/libavcodec/libswscale, behind
// PIMPL: no libav type appears here. Frames are plcr::Image (packed BGR24).
//
// VideoReader decodes the best video stream of any container FFmpeg knows and
// converts every frame to BGR24 (swscale, BT.601 matrix; full range when the
// stream says so). VideoWriter encodes H.264 (libx264) in MP4, yuv420p,
// "+faststart" (the moov box before the media data), time base 1/fps.
//
// Neither keeps a queue of frames: memory is bounded by the codec's own
// buffers (x264's lookahead, the decoder's reference frames).
//
// Side effect: the first Open of either class routes libav's log away from
// stderr (x264's banner, the demuxers' warnings, "[h264 @ 0x...] error while
// decoding MB" lines): problems reach the caller as exceptions, and the
// decoder's own error lines as VideoReader::warnings().
#pragma once

#include "util/cancel.h"
#include "video/image.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace plcr {

struct VideoInfo {
  // The picture as displayed, and so as Read returns it: the coded size,
  // turned by rotation_degrees (a portrait phone video is taller than wide).
  int width = 0;
  int height = 0;
  int coded_width = 0;  // the stream's coded picture size (its first frame's)
  int coded_height = 0;
  // Clockwise turn of every decoded frame, from the stream's display matrix
  // (a phone's "rotate" tag): 0, 90, 180 or 270; as ffmpeg and OpenCV show it.
  int rotation_degrees = 0;
  double fps = 0;               // average frame rate (0 when the container does not say, or says above 1000)
  int64_t frame_count = -1;     // from the container, -1 unknown
  double duration_seconds = 0;  // from the container, 0 unknown
  std::string codec;            // FFmpeg's codec name ("h264", "mpeg4", ...)
};

// True for "-" (stdin), "pipe:N" and URLs ("scheme://..."): sources read
// forward only, that may stall.
bool IsVideoPipeOrUrl(const std::string& path);

struct VideoReadOptions {
  // Cancel() breaks off a read that waits (libav's interrupt callback; a
  // pipe is read in slices that look at it): Read then returns false.
  CancelToken cancel;
  // A pipe or URL: a read that gets no data for this long ends the video
  // there (Read returns false, timed_out() says so; in Open: InputError).
  // 0 = wait for ever. Regular files are never timed out.
  double idle_timeout_seconds = 0;
};

class VideoReader {
 public:
  // Throws InputError naming the file: missing, a directory, not a video, no
  // video stream, unsupported codec, a display matrix that is not a turn by
  // a multiple of 90 degrees (mirrored or skewed). threads: the decoder's
  // threads, 0 = libavcodec's automatic (about one per core); plcr video
  // passes its --threads, so that --threads 1 uses one core.
  // A pipe (stdin) holding an MP4/MOV whose index (moov) is after its media
  // data cannot be read forward: InputError saying so. Open fails too when
  // the source stalls for idle_timeout_seconds or options.cancel stops it
  // (InputError; the caller tells the two apart by its token).
  static std::unique_ptr<VideoReader> Open(const std::string& path, int threads = 0,
                                           const VideoReadOptions& options = VideoReadOptions());
  ~VideoReader();
  VideoReader(const VideoReader&) = delete;
  VideoReader& operator=(const VideoReader&) = delete;

  const VideoInfo& info() const;
  // Next frame as BGR24 in *frame, info().width x info().height (turned by
  // the display matrix; the buffer is reused); false at the end of the
  // stream. A frame of another coded size (a stream whose resolution changes)
  // is scaled to the first frame's size, and warnings() says so. A decode
  // error in the middle of the stream throws InputError naming the file and
  // the frame index. A truncated file ends early: Read returns false,
  // frames_read() says how many frames came.
  bool Read(Image* frame);
  // Frames returned by Read so far.
  int64_t frames_read() const;
  // Presentation time of the frame Read returned last, in seconds from the
  // first frame's (its timestamp: right for variable-frame-rate video; a
  // frame without one is put 1/fps after the previous frame).
  double frame_time_seconds() const;
  // True when the stream ended because the file was cut short (the demuxer
  // failed to read, or a packet was marked corrupt) rather than at its end.
  bool truncated() const;
  // True when the stream ended because the source gave no data for
  // VideoReadOptions::idle_timeout_seconds (a stalled pipe or URL).
  bool timed_out() const;
  // What the reading met that a user should hear about, one line each: the
  // resolution changed (and from which frame), the decoder reported errors
  // (how many, the first one's text), the timestamps went backwards.
  std::vector<std::string> warnings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  VideoReader();
};

struct EncoderOptions {
  int crf = 23;                     // x264 constant rate factor, 0 (lossless) to 51
  std::string preset = "veryfast";  // an x264 preset: ultrafast ... placebo
  // Fragmented MP4 (movflags frag_keyframe+empty_moov+default_base_moof
  // instead of +faststart): the file plays while it is written, a fragment
  // per keyframe (x264's keyframe interval, at most 250 frames).
  bool fragmented = false;
  // x264's threads, 0 = its automatic choice (about 1.5 per core); plcr video
  // sets its --threads here, so that --threads 1 uses one core.
  int threads = 0;
  bool Check(std::string* error) const;
};

class VideoWriter {
 public:
  // H.264 (libx264) in MP4, yuv420p, movflags +faststart, time base 1/fps as a
  // rational (an integer rate stays integer, 25 -> 25/1; a rate near
  // n * 1000/1001 becomes that NTSC rate, 29.97 -> 30000/1001; otherwise the
  // closest rational with a denominator up to 100000). Every packet gets its
  // pts, dts and duration. yuv420p needs an even size: an odd width or height
  // is padded by one column/row that repeats the last one; Write still takes
  // frames of the size given here (input_width() x input_height()), and the
  // file has width() x height(). Timestamps are in 1/(1000 fps) ticks, so a
  // frame may carry its own time (variable frame rate). Writes to path + ".part-<pid>" (PartPath) and
  // renames it to path in Close(). Throws OutputError naming the path (unwritable folder,
  // invalid fps or size, encoder unavailable), OptionError for bad options.
  static std::unique_ptr<VideoWriter> Open(const std::string& path, int width, int height, double fps,
                                           const EncoderOptions& options = EncoderOptions());
  // If Close() was not called, finishes the file anyway so that it is
  // playable (flush, trailer, rename); errors are swallowed here.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // frame must be input_width() x input_height(), else std::invalid_argument
  // (a bug in the caller). Throws OutputError when encoding or writing fails.
  // Calling Write after Close is a bug too (std::logic_error).
  void Write(const Image& frame);
  // The same, shown at time_seconds from the start (the source frame's
  // presentation time): a variable-frame-rate video keeps its timing. Times
  // must increase; one that does not is put one tick after the previous frame.
  void Write(const Image& frame, double time_seconds);
  // Flush the encoder, write the trailer (moves moov to the front), rename
  // .part to the final path. Idempotent. Throws OutputError naming the path,
  // also when a Write failed before (the .part is then removed, no file made).
  void Close();
  // Ends without a file: the .part is removed (e.g. no frames were written:
  // an MP4 without a video stream does not play). Idempotent; Close after it
  // does nothing.
  void Discard();
  int64_t frames_written() const;

  // Size of the encoded video (even; the input size rounded up).
  int width() const;
  int height() const;
  // Size Write expects (what Open was given).
  int input_width() const;
  int input_height() const;
  bool padded() const { return width() != input_width() || height() != input_height(); }
  // The frame rate as the rational the file uses (e.g. 30000 / 1001).
  int fps_numerator() const;
  int fps_denominator() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  VideoWriter();
};

}  // namespace plcr
