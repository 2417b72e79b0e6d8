// plcr eval --protocol sequence (eval/sequence.h) on the tiny synthetic set:
// its clips, what the variants measure, and the reports.
#include "../common/synthetic_eval.h"
#include "eval/sequence.h"
#include "skeleton/synthetic.h"
#include "util/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace plcr {
namespace {

EvalOptions SequenceOptions() {
  EvalOptions o = test::SmallEvalOptions();
  o.protocol = "sequence";
  o.methods = {"default"};
  o.noise = {0, 0.05};
  o.clip_frames = 20;
  o.clips_per_trial = 2;
  return o;
}

// The test set: per subject of SyntheticEvalSet one walk of 40 frames at 30 Hz
// whose phase advances smoothly (about a step a second), so the frames are a
// motion (SyntheticMotion's poses are independent draws).
Dataset SmoothWalks() {
  Dataset d;
  int trial = 0;
  for (const char* subject : {"01", "02", "03"}) {
    DatasetTrial t;
    t.entry = {"walking", "main", subject, std::string("walk_") + subject, ++trial};
    t.clip.rig = "daz";
    t.clip.frame_time = 1.0 / 30;
    for (int f = 0; f < 40; ++f) {
      const double phase = 0.7 * trial + 0.2 * f;
      SyntheticPoseAngles a;
      a.r_hip_flex = 0.45 * std::sin(phase);
      a.l_hip_flex = -0.45 * std::sin(phase);
      a.r_knee_flex = 0.6 * std::max(0.0, std::sin(phase + 1.2));
      a.l_knee_flex = 0.6 * std::max(0.0, -std::sin(phase + 1.2));
      a.r_shoulder_flex = -0.35 * std::sin(phase);
      a.l_shoulder_flex = 0.35 * std::sin(phase);
      a.torso_twist = 0.1 * std::sin(phase);
      a.heading = 0.9 * trial;
      t.clip.joints_in_world.push_back(SyntheticPose(a, Eigen::Vector3d(0, 95, 1.2 * f)));
    }
    d.trials.push_back(t);
  }
  return d;
}

const SequenceReport& Report() {
  static const SequenceReport report =
      RunSequenceEvaluation(test::SyntheticEvalSet(), SmoothWalks(), SequenceOptions());
  return report;
}

TEST(SequenceProtocol, ClipsEveryTrialOfEverySubject) {
  const SequenceReport& r = Report();
  ASSERT_EQ(r.rounds.size(), 3u);  // three subjects
  EXPECT_EQ(r.clips, 3 * 2);       // a trial of 40 frames each: 2 clips of 20
  EXPECT_EQ(r.frames, r.clips * 20);
  EXPECT_NEAR(r.frame_rate, 30.0, 1e-9);
  ASSERT_EQ(r.variants.size(), SequenceVariants().size());
  for (const std::string& v : r.variants)
    for (size_t level = 0; level < r.noise.size(); ++level) {
      const SequenceSums p = r.Pooled(v, level);
      EXPECT_EQ(p.frames, r.frames) << v;
      EXPECT_LE(p.hits, p.frames) << v;
      EXPECT_GE(p.depth_frames, p.depth_flipped) << v;
      EXPECT_GT(p.accel_count, 0) << v;
      EXPECT_GT(p.cpu_seconds, 0.0) << v;
      EXPECT_GT(p.pmp_runs, 0) << v;
    }
  for (const EvalRound& round : r.rounds) EXPECT_GT(round.train_poses, 0) << round.name;
}

TEST(SequenceProtocol, TheTruthsAccelerationIsTheSameForEveryVariant) {
  const SequenceReport& r = Report();
  const SequenceSums cold = r.Pooled("independent frames", 1), smooth = r.Pooled("cold + One Euro", 1);
  // Both reconstruct every frame here, so the same neighbour triples are scored.
  ASSERT_EQ(cold.failures, 0);
  ASSERT_EQ(smooth.failures, 0);
  EXPECT_DOUBLE_EQ(cold.accel_truth_sum, smooth.accel_truth_sum);
  EXPECT_GT(cold.accel_truth_sum, 0.0);
}

TEST(SequenceProtocol, SmoothingLowersTheJitterOfNoisyFrames) {
  const SequenceReport& r = Report();
  const SequenceSums cold = r.Pooled("independent frames", 1), smooth = r.Pooled("cold + One Euro", 1);
  EXPECT_LT(smooth.accel_output_sum, cold.accel_output_sum);
  EXPECT_LT(smooth.accel_error_sum, cold.accel_error_sum);
  // The warm start does less work than the cold search.
  EXPECT_LT(r.Pooled("video (warm + One Euro)", 1).pmp_runs, smooth.pmp_runs);
}

TEST(SequenceProtocol, ReportsHoldEveryVariantAndRound) {
  const SequenceReport& r = Report();
  const std::string md = FormatMarkdown(r);
  for (const std::string& v : r.variants) EXPECT_THAT(md, testing::HasSubstr("| " + v + " | 0.05 |"));
  for (const EvalRound& round : r.rounds) EXPECT_THAT(md, testing::HasSubstr(round.name));
  const nlohmann::json j = ToJson(r);
  ASSERT_EQ(j["rows"].size(), r.variants.size() * r.noise.size());
  for (const auto& row : j["rows"]) {
    EXPECT_EQ(row["rounds"].size(), r.rounds.size());
    int frames = 0;
    for (const auto& round : row["rounds"]) frames += round["frames"].get<int>();
    EXPECT_EQ(frames, r.frames);
    EXPECT_GE(row["rec_rate"].get<double>(), 0.0);
    EXPECT_LE(row["rec_rate"].get<double>(), 1.0);
  }
}

TEST(SequenceProtocol, RefusesAnotherProtocolAndSeveralMethods) {
  EvalOptions o = SequenceOptions();
  o.methods = {"default", "sparse"};
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_THAT(why, testing::HasSubstr("one method"));
  o = SequenceOptions();
  o.clip_frames = 2;
  EXPECT_FALSE(o.Check(&why));
  o = SequenceOptions();
  o.protocol = "loso";
  EXPECT_THROW(RunSequenceEvaluation(test::SyntheticEvalSet(), test::SyntheticEvalSet(), o), OptionError);
}

}  // namespace
}  // namespace plcr
