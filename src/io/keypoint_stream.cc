#include "io/keypoint_stream.h"

#include "util/option_names.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <deque>
#include <map>
#include <thread>
#include <unordered_set>

#include <dirent.h>
#include <poll.h>
#include <sys/inotify.h>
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
      if (BeyondSpan(frame.frame, where)) continue;
      if (first_frame_ < 0) first_frame_ = frame.frame;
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
      if (!discarding_)
        buffer_.append(chunk, static_cast<size_t>(n));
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

// A followed folder. New files are found by inotify (Linux): a poll reads
// the events that came since the last one, so its cost does not grow with
// the files already consumed (a listing of the folder at every poll did:
// 6000 files took 42.6 s to follow, 1.7 s to read as a plain folder). The
// folder is listed once at the start, and again only while the producer is
// quiet (no event for kQuietRescanSeconds) as a check that inotify sees its
// writes: a file found then that inotify missed (a network file system)
// switches to listing at every poll. A listing takes a name as new only when
// its frame number is above the last frame returned and it is not pending,
// without a stat or a parse of the others.
class FolderFollower final : public KeypointStream {
 public:
  FolderFollower(std::string dir, const KeypointReadOptions& read, const KeypointStreamOptions& options,
                 const CancelToken& cancel)
      : KeypointStream(std::move(dir), read, options, cancel),
        prefix_(source_.empty() || source_.back() == '/' ? source_ : source_ + "/"),
        created_(Clock::now()) {}
  ~FolderFollower() override {
    if (inotify_ >= 0) ::close(inotify_);
  }
  FolderFollower(const FolderFollower&) = delete;
  FolderFollower& operator=(const FolderFollower&) = delete;

  std::optional<KeypointFrame> Next() override {
    for (;;) {
      if (cancel_.cancelled()) return std::nullopt;
      if (!started_ && !Start()) continue;  // waiting for the folder to be made
      Poll();
      while (!pending_.empty()) {
        const auto [frame, path] = *pending_.begin();
        const bool later_exists = pending_.size() > 1;
        const bool ending = sentinel_ || idle_ || removed_;
        if (BeyondSpan(frame, path)) {
          pending_.erase(pending_.begin());
          Consumed(path);
          ++stats_.lines;
          continue;
        }
        std::string why;
        std::optional<KeypointFrame> f = TryParse(path, frame, &why);
        if (f) {
          pending_.erase(pending_.begin());
          Consumed(path);
          if (first_frame_ < 0) first_frame_ = frame;
          last_frame_ = frame;
          ++stats_.lines;
          return f;
        }
        // Perhaps half written: wait for it while it is the newest file.
        if (!later_exists && !ending) break;
        pending_.erase(pending_.begin());
        Consumed(path);
        ++stats_.lines;
        Skip(why + (later_exists ? "" : " (the stream ended with this file: cut short?)"));
      }
      if (pending_.empty() && (sentinel_ || idle_ || removed_)) {
        stats_.sentinel = sentinel_;
        stats_.idle_timeout = !sentinel_ && !removed_ && idle_;
        stats_.folder_removed = !sentinel_ && removed_;
        return std::nullopt;
      }
      if (options_.idle_timeout_seconds > 0 && SecondsSince(last_new_) >= options_.idle_timeout_seconds) {
        idle_ = true;  // one more pass: parse or skip what is left
        continue;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_seconds));
    }
  }

 private:
  // How long without an inotify event before the folder is listed once more.
  static constexpr double kQuietRescanSeconds = 1.0;
  // Names consumed lately: a second event for one of them (its IN_CLOSE_WRITE
  // after the IN_CREATE it was read on) is not a new file.
  static constexpr size_t kRecentNames = 1024;

  // The folder exists: watch it, then list it. False (after a poll's sleep)
  // while it does not exist yet; throws when it is a file, or when it has not
  // appeared within the idle timeout.
  bool Start() {
    std::error_code ec;
    const fs::file_status status = fs::status(source_, ec);
    if (fs::exists(status) && !fs::is_directory(status))
      throw InputError(source_, "is a file, " + OptionName("video.follow") + " expects a folder of OpenPose files");
    if (!fs::exists(status)) {
      if (options_.idle_timeout_seconds > 0 && SecondsSince(created_) >= options_.idle_timeout_seconds)
        throw InputError(source_, fmt::format("no such folder after waiting {:g} s ({}) for it to be made ({} "
                                              "expects the folder OpenPose writes into)",
                                              options_.idle_timeout_seconds, OptionName("stream.idle_timeout_seconds"),
                                              OptionName("video.follow")));
      std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_seconds));
      return false;
    }
    started_ = true;
    last_new_ = last_event_ = Clock::now();
    inotify_ = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (inotify_ >= 0 && ::inotify_add_watch(inotify_, source_.c_str(),
                                             IN_CREATE | IN_CLOSE_WRITE | IN_MOVED_TO | IN_DELETE_SELF | IN_MOVE_SELF |
                                                 IN_ONLYDIR) < 0) {
      ::close(inotify_);
      inotify_ = -1;
    }
    List();  // after the watch: a file made in between is seen twice, not missed
    return true;
  }

  // New names since the last poll: the inotify events, or a listing.
  void Poll() {
    if (inotify_ < 0) {
      List();
      return;
    }
    ReadEvents();
    // Quiet for a while: list once, in case inotify does not see this
    // folder's writes. Files found that no event names (read after the
    // listing, so that one made meanwhile is not taken as missed) mean it
    // does not: list at every poll from now on.
    if (!removed_ && pending_.empty() && SecondsSince(last_event_) >= kQuietRescanSeconds) {
      last_event_ = Clock::now();
      if (List() > 0 && !ReadEvents()) {
        ::close(inotify_);
        inotify_ = -1;
      }
    }
  }

  // The inotify events that came: new names, the folder gone. True when there were any.
  bool ReadEvents() {
    alignas(inotify_event) char buffer[1 << 14];
    bool any = false;
    for (;;) {
      const ssize_t n = ::read(inotify_, buffer, sizeof buffer);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EAGAIN) break;
        throw InputError(source_, fmt::format("cannot watch the followed folder: {}", std::strerror(errno)));
      }
      if (n == 0) break;
      any = true;
      last_event_ = Clock::now();
      for (ssize_t at = 0; at < n;) {
        const auto* e = reinterpret_cast<const inotify_event*>(buffer + at);
        at += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
        if (e->mask & IN_Q_OVERFLOW) {
          List();  // events were lost: the names above the last frame are listed
          continue;
        }
        if (e->mask & (IN_DELETE_SELF | IN_MOVE_SELF | IN_IGNORED)) {
          removed_ = true;
          continue;
        }
        if (e->len > 0 && !(e->mask & IN_ISDIR)) Found(e->name);
      }
    }
    return any;
  }

  // Lists the folder; the number of new frame files found. A folder that is
  // gone ends the stream (removed_), any other failure throws.
  int List() {
    DIR* dir = ::opendir(source_.c_str());
    if (!dir) {
      if (errno == ENOENT || errno == ENOTDIR) {
        removed_ = true;
        return 0;
      }
      throw InputError(source_, fmt::format("cannot list the followed folder: {}", std::strerror(errno)));
    }
    ++stats_.folder_listings;
    int found = 0;
    for (;;) {
      errno = 0;
      const dirent* e = ::readdir(dir);
      if (!e) break;
      const std::string_view name(e->d_name);
      if (name == kFollowSentinel) {
        sentinel_ = true;
        continue;
      }
      const std::optional<int64_t> number = OpenPoseFrameNumber(name);
      // A frame at or before the last one returned is not new (or, new, too
      // late: only inotify can tell, and counts it).
      if (!number || *number <= last_frame_) continue;
      if (*number <= kMaxFrameNumber) {
        const auto it = pending_.find(static_cast<int>(*number));
        if (it != pending_.end() && std::string_view(it->second).substr(prefix_.size()) == name) continue;
      }
      if (recent_set_.count(std::string(name))) continue;
      found += Found(name) ? 1 : 0;
    }
    const int saved = errno;
    ::closedir(dir);
    if (saved != 0) throw InputError(source_, fmt::format("cannot list the followed folder: {}", std::strerror(saved)));
    return found;
  }

  // A name that appeared: the sentinel, a new frame file (pending), or a file
  // skipped and counted (a frame number out of range, a frame at or before the
  // last one returned, a second file of a pending frame). True when it was new.
  bool Found(std::string_view name) {
    if (name == kFollowSentinel) {
      sentinel_ = true;
      return true;
    }
    const std::optional<int64_t> number = OpenPoseFrameNumber(name);
    if (!number) return false;
    const std::string path = prefix_ + std::string(name);
    if (recent_set_.count(std::string(name))) return false;
    const auto pending = *number <= kMaxFrameNumber ? pending_.find(static_cast<int>(*number)) : pending_.end();
    if (pending != pending_.end() && pending->second == path) return false;  // an event for a pending file
    last_new_ = Clock::now();
    if (*number > kMaxFrameNumber) {
      SkipFile(path,
               fmt::format("{}: the frame number {} of the file name is out of range (0 to {}): skipped", path, *number,
                           kMaxFrameNumber),
               false);
      return true;
    }
    const int frame = static_cast<int>(*number);
    if (frame <= last_frame_) {
      SkipFile(path, fmt::format("{}: frame {} appeared after frame {}: skipped", path, frame, last_frame_), true);
      return true;
    }
    if (pending != pending_.end()) {
      SkipFile(path, fmt::format("{}: frame {} again (already {}): skipped", path, frame, pending->second), true);
      return true;
    }
    pending_.emplace(frame, path);
    return true;
  }

  void SkipFile(const std::string& path, const std::string& reason, bool backwards) {
    Consumed(path);
    ++stats_.lines;
    Skip(reason, backwards);
  }

  // path will not be taken again (returned or skipped).
  void Consumed(const std::string& path) {
    std::string name = path.substr(prefix_.size());
    if (!recent_set_.insert(name).second) return;
    recent_.push_back(std::move(name));
    if (recent_.size() > kRecentNames) {
      recent_set_.erase(recent_.front());
      recent_.pop_front();
    }
  }

  std::optional<KeypointFrame> TryParse(const std::string& path, int frame, std::string* why) {
    try {
      return ParseOpenPoseFrame(ReadFileToString(path, kMaxKeypointFileBytes), path, frame, read_, &layout_);
    } catch (const OptionError&) {
      throw;
    } catch (const InputError& e) {
      *why = e.what();
      return std::nullopt;
    }
  }

  std::string prefix_;  // source_ and a '/'
  Clock::time_point created_, last_new_, last_event_;
  bool started_ = false;
  int inotify_ = -1;
  std::map<int, std::string> pending_;  // frame -> path, not yet returned
  std::deque<std::string> recent_;      // the last kRecentNames names consumed, oldest first
  std::unordered_set<std::string> recent_set_;
  bool sentinel_ = false, idle_ = false, removed_ = false;
};

}  // namespace

bool KeypointStreamOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(idle_timeout_seconds >= 0 && std::isfinite(idle_timeout_seconds)))
    return fail(fmt::format("{} must be >= 0 seconds (0 = wait for ever), got {}",
                            OptionName("stream.idle_timeout_seconds"), idle_timeout_seconds));
  if (max_line_bytes < 2) return fail(fmt::format("max_line_bytes must be >= 2, got {}", max_line_bytes));
  if (!(poll_seconds > 0 && poll_seconds <= 10))
    return fail(fmt::format("poll_seconds must be in (0, 10], got {}", poll_seconds));
  if (max_frame_span < 0) return fail(fmt::format("max_frame_span must be >= 0, got {}", max_frame_span));
  return true;
}

void KeypointStream::Skip(const std::string& reason, bool backwards) {
  ++stats_.skipped;
  if (backwards) ++stats_.frames_backwards;
  if (stats_.skips.size() < KeypointStreamStats::kMaxSkipMessages) stats_.skips.push_back(reason);
}

bool KeypointStream::BeyondSpan(int frame, const std::string& where) {
  if (options_.max_frame_span <= 0 || first_frame_ < 0 ||
      int64_t{frame} - first_frame_ < int64_t{options_.max_frame_span})
    return false;
  Skip(
      fmt::format("{}: frame {} is more than {} frames after the stream's first frame {} (the span a stream may "
                  "have without {}): skipped",
                  where, frame, options_.max_frame_span - 1, first_frame_, OptionName("video.video")));
  return true;
}

namespace {
void CheckStreamOptions(const KeypointReadOptions& read, const KeypointStreamOptions& options) {
  std::string why;
  if (!read.Check(&why)) throw OptionError("keypoint options", why);
  if (!options.Check(&why)) throw OptionError("keypoint stream options", why);
}
}  // namespace

std::unique_ptr<KeypointStream> OpenKeypointLineStream(int fd, const std::string& name, const KeypointReadOptions& read,
                                                       const KeypointStreamOptions& options,
                                                       const CancelToken& cancel) {
  CheckStreamOptions(read, options);
  return std::make_unique<LineStream>(fd, name, read, options, cancel);
}

std::unique_ptr<KeypointStream> FollowOpenPoseFolder(const std::string& dir, const KeypointReadOptions& read,
                                                     const KeypointStreamOptions& options, const CancelToken& cancel) {
  CheckStreamOptions(read, options);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(dir, "is a file, " + OptionName("video.follow") + " expects a folder of OpenPose files");
  return std::make_unique<FolderFollower>(dir, read, options, cancel);
}

}  // namespace plcr
