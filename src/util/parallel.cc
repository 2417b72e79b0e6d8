#include "util/parallel.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <thread>

namespace plcr {

int ResolveThreads(int requested) {
  return requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void ParallelFor(int count, int threads, const std::function<void(int)>& fn) {
  threads = std::max(1, std::min(threads, count));
  if (threads == 1) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] { tbb::parallel_for(0, count, [&](int i) { fn(i); }); });
}

void ParallelForInCurrentArena(int count, const std::function<void(int)>& fn) {
  tbb::parallel_for(0, count, [&](int i) { fn(i); });
}

void RunInArena(int threads, const std::function<void()>& fn) {
  tbb::task_arena arena(std::max(1, threads));
  arena.execute(fn);
}

}  // namespace plcr
