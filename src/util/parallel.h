// Threads: the one reading of a --threads value and the one parallel loop
// (oneTBB, in an arena of that many threads; oneTBB stays in the .cc).
#pragma once

#include <functional>

namespace plcr {

// A thread count as the options give it: > 0 that many, else (0 = all) the
// hardware threads, at least 1.
int ResolveThreads(int requested);

// Runs fn(i) for every i in [0, count) on at most `threads` threads (a
// tbb::task_arena of that size; serially for 1); the first exception thrown by
// fn is rethrown once the loop stops.
void ParallelFor(int count, int threads, const std::function<void(int)>& fn);

// Runs fn(i) for every i in [0, count) in the calling thread's arena (as many
// threads as it allows: a caller's task_arena or thread limit holds).
void ParallelForInCurrentArena(int count, const std::function<void(int)>& fn);

// Runs fn in an arena of `threads` threads (so that parallel loops inside it use at most that many).
void RunInArena(int threads, const std::function<void()>& fn);

}  // namespace plcr
