#include "cli/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace plcr {

ProgressLine::ProgressLine(std::string command, std::string unit, bool quiet, double interval_seconds)
    : command_(std::move(command)),
      unit_(std::move(unit)),
      quiet_(quiet),
      tty_(::isatty(fileno(stderr)) != 0),
      interval_(tty_ ? 0.1 : interval_seconds) {}

ProgressLine::~ProgressLine() { Finish(); }

void ProgressLine::Update(int64_t done, int64_t total) {
  if (quiet_) return;
  const double elapsed = timer_.Seconds();
  const bool last = total > 0 && done >= total;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is printing
  // Without a terminal the last line is left to the command's own summary.
  if (!tty_ && last) return;
  if (!last && last_print_ >= 0 && elapsed - last_print_ < interval_) return;
  if (!tty_ && last_print_ < 0 && elapsed < interval_) return;  // short jobs print no progress
  last_print_ = elapsed;
  Print(done, total, elapsed);
}

void ProgressLine::Add(int64_t total) { Update(++done_, total); }

void ProgressLine::Print(int64_t done, int64_t total, double elapsed) {
  const double rate = done / std::max(elapsed, 1e-9);
  std::string text = total > 0 ? fmt::format("{}: {}/{} {}", command_, done, total, unit_)
                               : fmt::format("{}: {} {}", command_, done, unit_);
  text += fmt::format(", {:.1f} {}/s", rate, unit_);
  if (total > 0 && rate > 0 && done < total) text += fmt::format(", ETA {:.0f} s", (total - done) / rate);
  if (tty_) {
    std::fprintf(stderr, "\r\33[2K%s", text.c_str());
    line_open_ = true;
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (line_open_) std::fputc('\n', stderr);
  line_open_ = false;
}

}  // namespace plcr
