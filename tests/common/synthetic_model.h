// The synthetic training data and models of the tests (walking, jumping,
// boxing families of skeleton/synthetic.h): enough for the model, reconstruction,
// file and command tests without ../shared. One place for all of them: a set of
// families drawn in order from one seeded generator, and models trained on it.
#pragma once

#include "model/train.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/synthetic.h"

#include <initializer_list>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace plcr::test {

// poses: per_family poses of each family in the order given, all from one
// std::mt19937_64(seed); categories: the family's name per pose.
struct SyntheticSet {
  std::vector<JointPositions> poses;
  std::vector<std::string> categories;
};

inline const char* SyntheticCategory(SyntheticFamily family) {
  switch (family) {
    case SyntheticFamily::kWalk: return "walking";
    case SyntheticFamily::kJump: return "jumping";
    case SyntheticFamily::kPunch: return "boxing";
  }
  return "other";
}

inline SyntheticSet SyntheticTrainingSet(std::initializer_list<SyntheticFamily> families, int per_family,
                                         uint64_t seed) {
  std::mt19937_64 rng(seed);
  SyntheticSet set;
  for (SyntheticFamily family : families) {
    const std::vector<JointPositions> some = SyntheticMotion(family, per_family, rng);
    set.poses.insert(set.poses.end(), some.begin(), some.end());
    set.categories.insert(set.categories.end(), some.size(), SyntheticCategory(family));
  }
  return set;
}

// A model of the set, TrainOptions with max_depth (and the set's categories when with_categories).
inline PoseModel TrainSyntheticModel(const SyntheticSet& set, int max_depth, TrainSummary* summary = nullptr,
                                     bool with_categories = true) {
  TrainOptions options;
  options.max_depth = max_depth;
  return with_categories ? TrainModel(set.poses, options, summary, nullptr, set.categories)
                         : TrainModel(set.poses, options, summary);
}

// The reconstruction tests' model (the three families, 200 poses each, depth 4),
// built once per test binary.
inline const ReconstructionModel& SyntheticModel() {
  static const ReconstructionModel model(TrainSyntheticModel(
      SyntheticTrainingSet({SyntheticFamily::kWalk, SyntheticFamily::kJump, SyntheticFamily::kPunch}, 200, 21), 4));
  return model;
}

}  // namespace plcr::test
