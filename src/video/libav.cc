// The libav helpers VideoReader and VideoWriter share (internal/libav.h).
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

namespace plcr::libav_internal {
namespace {

// libav logs to stderr at AV_LOG_INFO by default (x264's banner and
// statistics, probing warnings, the decoder's "error while decoding MB"
// lines, all before our own messages). Ours are exceptions; libav's error
// lines are kept here instead (numbered, the last 64), and a VideoReader
// reports the ones logged while it was reading as warnings().
struct LibavLog {
  std::mutex mutex;
  int64_t count = 0;                                 // error lines logged so far
  std::deque<std::pair<int64_t, std::string>> last;  // (number, text)
};

LibavLog& TheLibavLog() {
  static LibavLog log;
  return log;
}

extern "C" void KeepLibavErrors(void* context, int level, const char* format, va_list args) {
  if (level > AV_LOG_ERROR) return;
  char line[512];
  int print_prefix = 1;
  av_log_format_line2(context, level, format, args, line, sizeof line, &print_prefix);
  std::string text(line);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  // "[h264 @ 0x55d1c0a2b3c0] error while decoding MB 3 4" -> "[h264] error while decoding MB 3 4".
  const size_t at = text.find(" @ 0x");
  if (!text.empty() && text[0] == '[' && at != std::string::npos) {
    const size_t close = text.find(']', at);
    if (close != std::string::npos) text.erase(at, close - at);
  }
  if (text.empty()) return;
  LibavLog& log = TheLibavLog();
  std::lock_guard<std::mutex> lock(log.mutex);
  log.last.emplace_back(++log.count, std::move(text));
  if (log.last.size() > 64) log.last.pop_front();
}

}  // namespace

std::string AvError(int code) {
  char buffer[AV_ERROR_MAX_STRING_SIZE] = {0};
  if (av_strerror(code, buffer, sizeof buffer) < 0) return fmt::format("libav error {}", code);
  return buffer;
}

// The text of the first error line libav logged after line number `after`, or "".
std::string FirstLibavErrorAfter(int64_t after) {
  LibavLog& log = TheLibavLog();
  std::lock_guard<std::mutex> lock(log.mutex);
  for (const auto& [number, text] : log.last)
    if (number > after) return text;
  return "";
}

int64_t LibavErrorCount() {
  LibavLog& log = TheLibavLog();
  std::lock_guard<std::mutex> lock(log.mutex);
  return log.count;
}

void QuietLibavOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    av_log_set_callback(KeepLibavErrors);
    if (av_log_get_level() > AV_LOG_ERROR) av_log_set_level(AV_LOG_ERROR);
  });
}

}  // namespace plcr::libav_internal
