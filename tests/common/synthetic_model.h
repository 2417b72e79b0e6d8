// A small model trained on synthetic motion (walking, jumping, boxing
// families; tree depth 4), built once per test binary: enough for the
// reconstruction tests without ../shared.
#pragma once

#include "model/train.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/synthetic.h"

#include <random>
#include <string>
#include <utility>
#include <vector>

namespace plcr::test {

inline const ReconstructionModel& SyntheticModel() {
  static const ReconstructionModel model = [] {
    std::mt19937_64 rng(21);
    std::vector<JointPositions> poses;
    std::vector<std::string> categories;
    for (auto [family, name] : {std::pair{SyntheticFamily::kWalk, "walking"}, std::pair{SyntheticFamily::kJump, "jumping"},
                                std::pair{SyntheticFamily::kPunch, "boxing"}}) {
      const auto some = SyntheticMotion(family, 200, rng);
      poses.insert(poses.end(), some.begin(), some.end());
      categories.insert(categories.end(), some.size(), name);
    }
    TrainOptions options;
    options.max_depth = 4;
    return ReconstructionModel(TrainModel(poses, options, nullptr, nullptr, categories));
  }();
  return model;
}

}  // namespace plcr::test
