// Progress of a long command on stderr. On a terminal: one line rewritten in
// place (at most ten times a second). Otherwise (a log file, a batch job): one
// line every few seconds, so a log shows the job is alive and how far it got.
#pragma once

#include "util/timer.h"

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

namespace plcr {

class ProgressLine {
 public:
  // command: the prefix ("lift"); unit: what is counted ("frames"). quiet:
  // print nothing. interval_seconds: between two lines when stderr is not a terminal.
  ProgressLine(std::string command, std::string unit, bool quiet, double interval_seconds = 5);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // done of total units (total <= 0: unknown). Any thread; cheap when no line is due.
  void Update(int64_t done, int64_t total);
  // One more unit done (of total): for parallel loops.
  void Add(int64_t total);
  // Ends the terminal line (the next output starts on a clean line). Idempotent.
  void Finish();

 private:
  void Print(int64_t done, int64_t total, double elapsed);
  std::string command_, unit_;
  bool quiet_, tty_;
  double interval_;
  Timer timer_;
  std::mutex mutex_;
  double last_print_ = -1;
  bool line_open_ = false;
  std::atomic<int64_t> done_{0};
};

}  // namespace plcr
