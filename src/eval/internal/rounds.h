// The rounds of plcr eval's protocols (paper, loso, cross; the sequence
// protocol uses loso's): which trials each round tests and trains on.
#pragma once

#include "eval/protocol.h"

#include <cstdint>
#include <string>
#include <vector>

namespace plcr {

// The protocols' seed mixer (SplitMix64's finalizer).
inline uint64_t SplitMix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// One round: the trials it tests and the trials its model is trained on.
struct RoundPlan {
  EvalRound info;
  std::vector<const DatasetTrial*> test, train;
};

// The rounds of options.protocol ("sequence": loso's); *categories gets the table's rows.
// Throws InputError when a round has no test or no training trials.
std::vector<RoundPlan> PlanRounds(const Dataset& train, const Dataset& test, const EvalOptions& options,
                                  std::vector<std::string>* categories);

// The round's model: trained on its training trials' poses (with their
// categories and, with options.train.skeleton_per_rig, rig groups), on `threads` threads.
PoseModel TrainRoundModel(const RoundPlan& plan, const EvalOptions& options, int threads, int* train_poses);

}  // namespace plcr
