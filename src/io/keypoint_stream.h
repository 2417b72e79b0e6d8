// Keypoints as they arrive (docs/formats.md "Keypoint streams"): OpenPose
// frame objects one per line on a pipe (stdin), or an OpenPose folder that a
// detector is still writing (--follow). Frames come out one at a time, in
// increasing frame order; nothing is kept once it is returned, so memory does
// not grow with the stream. A bad line or file is skipped and counted (with
// its line and field in stats().skips), never fatal: a live stream goes on.
#pragma once

#include "io/keypoints.h"
#include "util/cancel.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace plcr {

struct KeypointStreamOptions {
  // The stream ends after this many seconds without new data (a line, or a
  // new file in a followed folder): a stalled writer never hangs the run.
  // 0 = wait for ever (until the end of the pipe, the sentinel file or Cancel).
  double idle_timeout_seconds = 30;
  // A line longer than this is skipped (counted) without being kept whole.
  int64_t max_line_bytes = int64_t{16} << 20;
  // How often a followed folder is looked at again, seconds.
  double poll_seconds = 0.02;
  // > 0: a frame more than this many frames after the stream's first frame
  // is skipped (counted) like a bad line (plcr video without --video:
  // kMaxFrameSpan); 0 = no bound.
  int max_frame_span = 0;
  bool Check(std::string* error) const;
};

// The name of the file that ends a followed folder (written by the producer when it is done).
inline constexpr const char* kFollowSentinel = "END";

struct KeypointStreamStats {
  int64_t lines = 0;             // lines (or files) read, the skipped ones included
  int64_t skipped = 0;           // lines (or files) skipped: bad JSON, a bad field, a frame not after the previous one
  int64_t frames_backwards = 0;  // of those, frames whose number was not after the previous frame's
  std::vector<std::string> skips;  // the first kMaxSkipMessages reasons, "<stdin>: line 7: ..."
  bool ended_mid_line = false;     // the pipe ended without the last line's newline (that line was still parsed)
  bool idle_timeout = false;       // ended by idle_timeout_seconds without data
  bool sentinel = false;           // a followed folder ended by its END file
  bool folder_removed = false;     // a followed folder was removed (or renamed away): the stream ended there
  int64_t folder_listings = 0;     // a followed folder: times it was listed whole (once, unless inotify is missing)
  static constexpr size_t kMaxSkipMessages = 20;
};

class KeypointStream {
 public:
  virtual ~KeypointStream() = default;
  // The next frame, or nullopt at the end of the stream (or once cancelled).
  // Throws InputError only when the source itself fails (a read error, a
  // followed folder that cannot be listed or never appears); bad content is
  // skipped and counted.
  virtual std::optional<KeypointFrame> Next() = 0;
  // The layout of the people seen so far (the first person sets it).
  std::optional<KeypointLayout> layout() const { return layout_.layout; }
  const KeypointStreamStats& stats() const { return stats_; }
  const std::string& source() const { return source_; }

 protected:
  KeypointStream(std::string source, const KeypointReadOptions& read, const KeypointStreamOptions& options,
                 const CancelToken& cancel)
      : source_(std::move(source)), read_(read), options_(options), cancel_(cancel) {}
  void Skip(const std::string& reason, bool backwards = false);
  // True (and the frame skipped, counted) when frame is beyond
  // options_.max_frame_span from the first frame returned; `where` names it.
  bool BeyondSpan(int frame, const std::string& where);
  std::string source_;
  KeypointReadOptions read_;
  KeypointStreamOptions options_;
  CancelToken cancel_;
  OpenPoseFolderLayout layout_;
  KeypointStreamStats stats_;
  int last_frame_ = -1;
  int first_frame_ = -1;  // the first frame returned (-1: none yet)
};

// Lines from the file descriptor fd (not closed; "-" on the command line is
// fd 0), named `name` in messages. Each non-empty line is one frame
// (ParseKeypointLine; without a "frame" field, the previous frame + 1, the
// first 0). Throws OptionError for bad options.
std::unique_ptr<KeypointStream> OpenKeypointLineStream(int fd, const std::string& name, const KeypointReadOptions& read,
                                                       const KeypointStreamOptions& options,
                                                       const CancelToken& cancel = CancelToken());

// The OpenPose folder dir as a detector writes it: the files there and every
// *_<12 digits>_keypoints.json file that appears later, in frame order. A file
// that does not parse yet is waited for (it may be half written) until a
// later frame's file appears (then it is skipped, counted) or the stream
// ends. Skipped and counted too, as a stream's bad lines are: a file whose
// frame is at or before the last one returned or of a frame already waiting
// (a duplicate; both counted in frames_backwards), a frame number above
// kMaxFrameNumber. Ends when the file END appears (after the files before
// it), after idle_timeout_seconds without a new file, or when the folder is
// removed (stats().folder_removed). A folder that does not exist yet is
// waited for, up to idle_timeout_seconds (then Next throws InputError).
// New files are found by inotify, so a poll costs the same however many
// files were consumed. Throws InputError when dir is a file.
std::unique_ptr<KeypointStream> FollowOpenPoseFolder(const std::string& dir, const KeypointReadOptions& read,
                                                     const KeypointStreamOptions& options,
                                                     const CancelToken& cancel = CancelToken());

}  // namespace plcr
