// Thread counts and the parallel loop (util/parallel.h).
#include "util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace plcr {
namespace {

TEST(Parallel, ResolveThreads) {
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_EQ(ResolveThreads(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EXPECT_GE(ResolveThreads(-1), 1);
}

TEST(Parallel, EveryIndexOnceAndAtMostTheThreadsAsked) {
  for (int threads : {1, 2, 4}) {
    std::vector<std::atomic<int>> hits(1000);
    std::mutex mutex;
    std::set<std::thread::id> workers;
    ParallelFor(1000, threads, [&](int i) {
      ++hits[i];
      std::lock_guard<std::mutex> lock(mutex);
      workers.insert(std::this_thread::get_id());
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
    EXPECT_LE(static_cast<int>(workers.size()), threads);
  }
  int calls = 0;
  ParallelFor(0, 4, [&](int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(Parallel, RethrowsTheWorkersException) {
  for (int threads : {1, 3})
    EXPECT_THROW(ParallelFor(100, threads,
                             [](int i) {
                               if (i == 42) throw std::runtime_error("item 42");
                             }),
                 std::runtime_error);
}

}  // namespace
}  // namespace plcr
