// Wall-clock timer, the thread's CPU time and the process's peak memory.
#pragma once

#include <chrono>
#include <cstdint>

namespace plcr {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// CPU time of the calling thread, seconds (CLOCK_THREAD_CPUTIME_ID): for
// benchmarks on a shared machine, where wall time counts the other processes too.
double ThreadCpuSeconds();

// Peak resident set size of this process so far, in bytes (getrusage).
int64_t PeakMemoryBytes();

}  // namespace plcr
