// A synthetic evaluation set in memory (as LoadDatasets would return it) and
// small options for it: what the eval tests run RunEvaluation on.
#pragma once

#include "eval/protocol.h"
#include "skeleton/synthetic.h"

#include <random>
#include <string>
#include <utility>

namespace plcr::test {

// Three subjects, each walking, jumping and boxing: 3 leave-one-subject-out rounds.
inline Dataset SyntheticEvalSet() {
  Dataset d;
  std::mt19937_64 rng(5);
  int trial = 0;
  for (const char* subject : {"01", "02", "03"})
    for (auto [family, category] :
         {std::pair{SyntheticFamily::kWalk, "walking"}, std::pair{SyntheticFamily::kJump, "jumping"},
          std::pair{SyntheticFamily::kPunch, "boxing"}}) {
      DatasetTrial t;
      t.entry = {category, "main", subject, std::string(subject) + "_" + std::to_string(++trial), trial};
      t.clip.rig = "daz";
      t.clip.frame_time = 1.0 / 30;
      t.clip.joints_in_world = SyntheticMotion(family, 40, rng);
      d.trials.push_back(t);
    }
  return d;
}

// Two methods, two noise levels, a shallow tree, a few test poses per round.
inline EvalOptions SmallEvalOptions() {
  EvalOptions o;
  o.protocol = "loso";
  o.methods = {"default", "sparse"};
  o.noise = {0, 0.05};
  o.noise_methods = {"sparse"};
  o.max_poses_per_round = 12;
  o.train.max_depth = 3;
  o.threads = 2;
  return o;
}

}  // namespace plcr::test
