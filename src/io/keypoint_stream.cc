#include "io/keypoint_stream.h"

#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include <poll.h>
#include <unistd.h>

namespace plcr {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// How long one wait lasts at most: the cancel token is looked at between two.
constexpr int kWaitSliceMs = 50;

class LineStream final : public KeypointStream {
 public:
  LineStream(int fd, std::string name, const KeypointReadOptions& read, const KeypointStreamOptions& options,
             const CancelToken& cancel)
      : KeypointStream(std::move(name), read, options, cancel), fd_(fd) {}

  std::optional<KeypointFrame> Next() override {
    std::string line;
    while (ReadLine(&line)) {
      const std::string where = fmt::format("{}: line {}", source_, stats_.lines);
      if (line.find_first_not_of(" \t\r") == std::string::npos) {
        --stats_.lines;  // blank lines are not counted
        continue;
      }
      KeypointFrame frame;
      try {
        frame = ParseKeypointLine(line, where, last_frame_ + 1, read_, &layout_);
      } catch (const OptionError&) {
        throw;
      } catch (const InputError& e) {
        Skip(std::string(e.what()) + (ended_mid_line_ ? " (the stream ended in this line: cut short?)" : ""));
        continue;
      }
      if (frame.frame <= last_frame_) {
        Skip(fmt::format("{}: frame {} is not after the previous frame {}: skipped", where, frame.frame, last_frame_),
             true);
        continue;
      }
      last_frame_ = frame.frame;
      return frame;
    }
    return std::nullopt;
  }

 private:
  // The next line without its newline (the last one may lack it); false at
  // the end. A line longer than max_line_bytes is skipped here.
  bool ReadLine(std::string* line) {
    for (;;) {
      const size_t newline = buffer_.find('\n', scanned_);
      if (newline != std::string::npos) {
        ++stats_.lines;
        if (discarding_) {
          discarding_ = false;
          SkipLongLine();
          buffer_.erase(0, newline + 1);
          scanned_ = 0;
          continue;
        }
        if (static_cast<int64_t>(newline) > options_.max_line_bytes) {
          SkipLongLine();
          buffer_.erase(0, newline + 1);
          scanned_ = 0;
          continue;
        }
        line->assign(buffer_, 0, newline);
        buffer_.erase(0, newline + 1);
        scanned_ = 0;
        return true;
      }
      scanned_ = buffer_.size();
      if (static_cast<int64_t>(buffer_.size()) > options_.max_line_bytes) {
        discarding_ = true;  // keep nothing more of this line
        buffer_.clear();
        scanned_ = 0;
      }
      if (eof_) {
        if (buffer_.empty() && !discarding_) return false;
        ++stats_.lines;
        stats_.ended_mid_line = ended_mid_line_ = true;
        if (discarding_) {
          discarding_ = false;
          SkipLongLine();
          buffer_.clear();
          return false;
        }
        *line = std::move(buffer_);
        buffer_.clear();
        return true;
      }
      Fill();
    }
  }

  // Waits for data (in slices, so that Cancel and the idle timeout are seen)
  // and appends what there is; sets eof_ at the end of the pipe, the idle
  // timeout or a cancel.
  void Fill() {
    const Clock::time_point waiting_since = Clock::now();
    for (;;) {
      if (cancel_.cancelled()) {
        eof_ = true;
        buffer_.clear();
        discarding_ = false;
        return;
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = poll(&p, 1, kWaitSliceMs);
      if (ready < 0) {
        if (errno == EINTR) continue;
        throw InputError(source_, fmt::format("cannot wait for input: {}", std::strerror(errno)));
      }
      if (ready == 0) {
        if (options_.idle_timeout_seconds > 0 && SecondsSince(waiting_since) >= options_.idle_timeout_seconds) {
          stats_.idle_timeout = true;
          eof_ = true;
          return;
        }
        continue;
      }
      char chunk[1 << 16];
      const ssize_t n = read(fd_, chunk, sizeof chunk);
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        throw InputError(source_, fmt::format("cannot read: {}", std::strerror(errno)));
      }
      if (n == 0) {
        eof_ = true;
        return;
      }
      if (!discarding_) buffer_.append(chunk, static_cast<size_t>(n));
      else {
        const void* newline = std::memchr(chunk, '\n', static_cast<size_t>(n));
        if (newline) {  // the rest of the long line ends here: keep what follows it
          const char* next = static_cast<const char*>(newline);
          buffer_.assign("\n");
          buffer_.append(next + 1, static_cast<size_t>(chunk + n - next - 1));
        }
      }
      return;
    }
  }

  void SkipLongLine() {
    Skip(fmt::format("{}: line {}: longer than {} bytes: skipped", source_, stats_.lines, options_.max_line_bytes));
  }

  int fd_;
  std::string buffer_;
  size_t scanned_ = 0;  // buffer_[0, scanned_) has no newline
  bool eof_ = false;
  bool discarding_ = false;
  bool ended_mid_line_ = false;
};

class FolderFollower final : public KeypointStream {
 public:
  FolderFollower(std::string dir, const KeypointReadOptions& read, const KeypointStreamOptions& options,
                 const CancelToken& cancel)
      : KeypointStream(std::move(dir), read, options, cancel) {}

  std::optional<KeypointFrame> Next() override {
    Clock::time_point last_new = Clock::now();
    for (;;) {
      if (cancel_.cancelled()) return std::nullopt;
      const bool sentinel = Scan(&last_new);
      while (!pending_.empty()) {
        const auto [frame, path] = *pending_.begin();
        const bool later_exists = pending_.size() > 1;
        const bool ending = sentinel || idle_;
        std::string why;
        std::optional<KeypointFrame> f = TryParse(path, frame, &why);
        if (f) {
          pending_.erase(pending_.begin());
          last_frame_ = frame;
          ++stats_.lines;
          return f;
        }
        // Perhaps half written: wait for it while it is the newest file.
        if (!later_exists && !ending) break;
        pending_.erase(pending_.begin());
        ++stats_.lines;
        done_.insert(frame);
        Skip(why + (later_exists ? "" : " (the stream ended with this file: cut short?)"));
      }
      if (pending_.empty() && (sentinel || idle_)) {
        stats_.sentinel = sentinel;
        stats_.idle_timeout = !sentinel && idle_;
        return std::nullopt;
      }
      if (options_.idle_timeout_seconds > 0 && SecondsSince(last_new) >= options_.idle_timeout_seconds) {
        idle_ = true;  // one more pass: parse or skip what is left
        continue;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_seconds));
    }
  }

 private:
  // Lists the folder: new frame files into pending_ (a frame at or before the
  // last one returned is skipped, counted). True when the sentinel is there.
  bool Scan(Clock::time_point* last_new) {
    std::error_code ec;
    bool sentinel = false;
    fs::directory_iterator it(source_, ec), end;
    if (ec) throw InputError(source_, "cannot list the followed folder: " + ec.message());
    for (; it != end; it.increment(ec)) {
      if (ec) throw InputError(source_, "cannot list the followed folder: " + ec.message());
      const std::string name = it->path().filename().string();
      if (name == kFollowSentinel) {
        sentinel = true;
        continue;
      }
      const std::optional<int64_t> number = OpenPoseFrameNumber(name);
      if (!number || *number > kMaxFrameNumber) continue;
      const int frame = static_cast<int>(*number);
      if (done_.count(frame) || pending_.count(frame)) continue;
      *last_new = Clock::now();
      if (frame <= last_frame_) {
        done_.insert(frame);
        ++stats_.lines;
        Skip(fmt::format("{}: frame {} appeared after frame {}: skipped", it->path().string(), frame, last_frame_),
             true);
        continue;
      }
      pending_.emplace(frame, it->path().string());
    }
    return sentinel;
  }

  std::optional<KeypointFrame> TryParse(const std::string& path, int frame, std::string* why) {
    try {
      KeypointFrame f = ParseOpenPoseFrame(ReadFileToString(path, kMaxKeypointFileBytes), path, frame, read_, &layout_);
      done_.insert(frame);
      return f;
    } catch (const OptionError&) {
      throw;
    } catch (const InputError& e) {
      *why = e.what();
      return std::nullopt;
    }
  }

  std::map<int, std::string> pending_;  // frame -> path, not yet returned
  // Frames already returned or skipped. It grows by 4 bytes a frame (the
  // folder itself grows by a file a frame).
  std::set<int> done_;
  bool idle_ = false;
};

}  // namespace

bool KeypointStreamOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(idle_timeout_seconds >= 0 && std::isfinite(idle_timeout_seconds)))
    return fail(fmt::format("--idle-timeout must be >= 0 seconds (0 = wait for ever), got {}", idle_timeout_seconds));
  if (max_line_bytes < 2) return fail(fmt::format("max_line_bytes must be >= 2, got {}", max_line_bytes));
  if (!(poll_seconds > 0 && poll_seconds <= 10)) return fail(fmt::format("poll_seconds must be in (0, 10], got {}", poll_seconds));
  return true;
}

void KeypointStream::Skip(const std::string& reason, bool backwards) {
  ++stats_.skipped;
  if (backwards) ++stats_.frames_backwards;
  if (stats_.skips.size() < KeypointStreamStats::kMaxSkipMessages) stats_.skips.push_back(reason);
}

namespace {
void CheckStreamOptions(const KeypointReadOptions& read, const KeypointStreamOptions& options) {
  std::string why;
  if (!read.Check(&why)) throw OptionError("keypoint options", why);
  if (!options.Check(&why)) throw OptionError("keypoint stream options", why);
}
}  // namespace

std::unique_ptr<KeypointStream> OpenKeypointLineStream(int fd, const std::string& name,
                                                       const KeypointReadOptions& read,
                                                       const KeypointStreamOptions& options,
                                                       const CancelToken& cancel) {
  CheckStreamOptions(read, options);
  return std::make_unique<LineStream>(fd, name, read, options, cancel);
}

std::unique_ptr<KeypointStream> FollowOpenPoseFolder(const std::string& dir, const KeypointReadOptions& read,
                                                     const KeypointStreamOptions& options,
                                                     const CancelToken& cancel) {
  CheckStreamOptions(read, options);
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, "no such folder (--follow expects the folder OpenPose writes into)");
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "is a file, --follow expects a folder of OpenPose files");
  return std::make_unique<FolderFollower>(dir, read, options, cancel);
}

}  // namespace plcr
