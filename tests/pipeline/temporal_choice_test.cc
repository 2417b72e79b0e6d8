// Tests of the temporal choice among a frame's readings: the offline choice
// against a brute-force minimum over every path, a smooth track among
// distractors, empty frames, and the fixed lag.
#include "pipeline/temporal_choice.h"

#include "util/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace plcr {
namespace {

using Frames = std::vector<std::vector<TemporalCandidate>>;

JointPositions RandomPose(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0.0, 20.0);
  JointPositions p;
  for (int i = 0; i < kPoseDim; ++i) p.data()[i] = n(*rng);
  return p;
}

// The cost TemporalChooser minimizes, written out independently.
double PathCost(const Frames& frames, const std::vector<int>& path, double weight, double dt) {
  double total = 0;
  for (size_t t = 0; t < frames.size(); ++t) {
    if (frames[t].empty()) continue;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& c : frames[t]) best = std::min(best, c.score);
    total += frames[t][path[t]].score - best;
    if (t == 0 || frames[t - 1].empty()) continue;
    const JointPositions& a = frames[t][path[t]].joints_in_view;
    const JointPositions& b = frames[t - 1][path[t - 1]].joints_in_view;
    total += weight * (a - b).squaredNorm() / (0.5 * (a.squaredNorm() + b.squaredNorm())) / (30 * dt);
  }
  return total;
}

// Every path, by counting in mixed radix; the cheapest cost.
double BruteForceMinCost(const Frames& frames, double weight, double dt) {
  std::vector<int> path(frames.size(), 0);
  double best = std::numeric_limits<double>::infinity();
  while (true) {
    std::vector<int> p = path;
    for (size_t t = 0; t < frames.size(); ++t)
      if (frames[t].empty()) p[t] = -1;
    best = std::min(best, PathCost(frames, p, weight, dt));
    size_t t = 0;
    for (; t < frames.size(); ++t) {
      const int k = std::max<int>(1, static_cast<int>(frames[t].size()));
      if (++path[t] < k) break;
      path[t] = 0;
    }
    if (t == frames.size()) return best;
  }
}

TEST(TemporalChoice, OfflineChoiceIsTheCheapestPath) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> score(0.0, 3.0);
  for (int trial = 0; trial < 30; ++trial) {
    Frames frames(6);
    for (size_t t = 0; t < frames.size(); ++t) {
      const int k = (trial % 5 == 0 && t == 3) ? 0 : 1 + static_cast<int>(rng() % 3);  // some with an empty frame
      for (int i = 0; i < k; ++i) frames[t].push_back({RandomPose(&rng), score(rng)});
    }
    TemporalChoiceOptions options;
    options.motion_weight = trial % 3 == 0 ? 0.0 : 0.5 * trial;
    options.hypotheses = 3;
    const double dt = 1.0 / 25;
    const std::vector<int> choice = ChooseOverTrack(options, frames, dt);
    ASSERT_EQ(choice.size(), frames.size());
    for (size_t t = 0; t < frames.size(); ++t) {
      if (frames[t].empty()) {
        EXPECT_EQ(choice[t], -1);
      } else {
        ASSERT_GE(choice[t], 0);
        ASSERT_LT(choice[t], static_cast<int>(frames[t].size()));
      }
    }
    EXPECT_NEAR(PathCost(frames, choice, options.motion_weight, dt), BruteForceMinCost(frames, options.motion_weight, dt), 1e-9)
        << "trial " << trial;
  }
}

// A pose moving smoothly and, each frame, a distractor (its depth mirrored)
// that scores better on isolated frames: with the motion term the chooser
// stays on the smooth track; without it, it takes the better score.
TEST(TemporalChoice, StaysOnTheSmoothTrackThroughDistractors) {
  std::mt19937_64 rng(11);
  const JointPositions base = RandomPose(&rng);
  Frames frames;
  std::vector<int> truth;
  for (int t = 0; t < 40; ++t) {
    JointPositions pose = base;
    pose.row(0) += Eigen::RowVectorXd::Constant(kNumJoints, 0.5 * t);  // a slow sideways drift
    JointPositions mirrored = pose;
    mirrored.row(2) *= -1;
    const bool lure = t % 7 == 3;  // now and then the wrong reading scores better
    std::vector<TemporalCandidate> c = {{mirrored, lure ? 0.0 : 1.0}, {pose, lure ? 0.6 : 0.0}};
    if (t % 2) std::swap(c[0], c[1]);
    truth.push_back(t % 2 ? 0 : 1);
    frames.push_back(c);
  }
  TemporalChoiceOptions options;
  options.motion_weight = 4;
  EXPECT_EQ(ChooseOverTrack(options, frames, 1.0 / 30), truth);
  for (int lag : {1, 3, 8}) {
    options.lag = lag;
    TemporalChooser chooser(options);
    std::vector<int> choices;
    for (const auto& f : frames) {
      chooser.Push(f, 1.0 / 30);
      for (int c; chooser.Pop(&c);) choices.push_back(c);
    }
    chooser.Finish();
    for (int c; chooser.Pop(&c);) choices.push_back(c);
    EXPECT_EQ(choices, truth) << "lag " << lag;
  }
  options.motion_weight = 0;
  const std::vector<int> greedy = ChooseOverTrack(options, frames, 1.0 / 30);
  for (size_t t = 0; t < frames.size(); ++t) {
    const bool lure = t % 7 == 3;
    EXPECT_EQ(greedy[t] == truth[t], !lure) << "frame " << t;
  }
}

TEST(TemporalChoice, FinalAfterLagFramesAndInPushOrder) {
  std::mt19937_64 rng(3);
  TemporalChoiceOptions options;
  options.lag = 4;
  TemporalChooser chooser(options);
  int choice = 0;
  for (int t = 0; t < 4; ++t) {
    chooser.Push({{RandomPose(&rng), 0.0}, {RandomPose(&rng), 1.0}}, 0);
    EXPECT_FALSE(chooser.Pop(&choice)) << "frame " << t << " is final before the lag";
  }
  chooser.Push({}, 0);  // an empty frame
  ASSERT_TRUE(chooser.Pop(&choice));
  EXPECT_GE(choice, 0);
  EXPECT_FALSE(chooser.Pop(&choice));
  EXPECT_EQ(chooser.pending(), 4);
  chooser.Finish();
  std::vector<int> rest;
  while (chooser.Pop(&choice)) rest.push_back(choice);
  ASSERT_EQ(rest.size(), 4u);
  EXPECT_EQ(rest.back(), -1);  // the empty frame
  EXPECT_EQ(chooser.pending(), 0);
}

// With a lag at least the track's length the fixed-lag choice is the offline one.
TEST(TemporalChoice, LongLagEqualsOffline) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> score(0.0, 2.0);
  Frames frames(12);
  for (auto& f : frames)
    for (int i = 0; i < 4; ++i) f.push_back({RandomPose(&rng), score(rng)});
  TemporalChoiceOptions options;
  options.motion_weight = 2;
  options.lag = 12;
  TemporalChooser chooser(options);
  for (const auto& f : frames) chooser.Push(f, 0.04);
  chooser.Finish();
  std::vector<int> online;
  for (int c; chooser.Pop(&c);) online.push_back(c);
  EXPECT_EQ(online, ChooseOverTrack(options, frames, 0.04));
}

TEST(TemporalChoice, CheckRejectsBadOptions) {
  std::string why;
  TemporalChoiceOptions o;
  EXPECT_TRUE(o.Check(&why));
  o.hypotheses = 0;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("hypotheses"), std::string::npos);
  o = {};
  o.motion_weight = -1;
  EXPECT_FALSE(o.Check(&why));
  o = {};
  o.motion_weight = std::nan("");
  EXPECT_FALSE(o.Check(&why));
  o = {};
  o.lag = -1;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THROW(TemporalChooser{o}, OptionError);
}

}  // namespace
}  // namespace plcr
