// The warm search (ReconstructOptions::warm_*), its fallback to the cold
// search, and parallel runs, on the synthetic model.
#include "../common/synthetic_model.h"
#include "../common/test_camera.h"
#include "reconstruct/reconstruct.h"
#include "skeleton/synthetic.h"
#include "util/parallel.h"

#include <gtest/gtest.h>

#include <random>

namespace plcr {
namespace {

std::vector<Observation> WalkSequence(int frames, WeakPerspectiveCamera* camera) {
  return test::NoisyWalk(frames, 1.0, 5, camera);
}

ReconstructOptions DefaultOptions() {
  ReconstructOptions o;
  EXPECT_TRUE(ReconstructOptionsForMethod("default", &o));
  return o;
}

TEST(WarmStart, WarmSearchIsSmallerAndCarriesTheScore) {
  const ReconstructionModel& model = test::SyntheticModel();
  WeakPerspectiveCamera camera;
  const std::vector<Observation> frames = WalkSequence(12, &camera);
  const ReconstructOptions options = DefaultOptions();
  ReconstructResult previous;
  ASSERT_TRUE(Reconstruct(options, model, frames[0], &previous));
  EXPECT_EQ(previous.search, SearchKind::kCold);
  EXPECT_TRUE(std::isfinite(previous.score));
  int warm_frames = 0;
  for (size_t f = 1; f < frames.size(); ++f) {
    ReconstructResult cold, warm;
    ASSERT_TRUE(Reconstruct(options, model, frames[f], &cold));
    const WarmStart start{previous.anchor_node, previous.camera, previous.score};
    ASSERT_TRUE(Reconstruct(options, model, frames[f], &warm, &start));
    EXPECT_NE(warm.search, SearchKind::kCold);
    if (warm.search == SearchKind::kWarm) {
      ++warm_frames;
      // 3 + 3 runs from the previous camera, 2 + 2 from each torso camera.
      EXPECT_LE(warm.pmp_runs, 14);
      EXPECT_LT(warm.pmp_runs, cold.pmp_runs);
      EXPECT_LE(warm.score, start.score + options.warm_fallback);
    } else {
      // The cold search ran too, and the lower score won.
      EXPECT_GE(warm.pmp_runs, cold.pmp_runs);
      EXPECT_LE(warm.score, cold.score);
    }
    previous = warm;
  }
  EXPECT_GT(warm_frames, 0);
}

TEST(WarmStart, FallbackBoundDecidesWhenTheColdSearchRuns) {
  const ReconstructionModel& model = test::SyntheticModel();
  WeakPerspectiveCamera camera;
  const std::vector<Observation> frames = WalkSequence(2, &camera);
  ReconstructOptions options = DefaultOptions();
  ReconstructResult first;
  ASSERT_TRUE(Reconstruct(options, model, frames[0], &first));
  // A bound no warm result can meet: the cold search runs, and wins unless the warm score is lower.
  WarmStart strict{first.anchor_node, first.camera, -1e9};
  ReconstructResult r, cold;
  ASSERT_TRUE(Reconstruct(options, model, frames[1], &r, &strict));
  ASSERT_TRUE(Reconstruct(options, model, frames[1], &cold));
  EXPECT_EQ(r.search, SearchKind::kWarmThenCold);
  EXPECT_LE(r.score, cold.score);
  // No bound (NaN score, or an infinite warm_fallback): never.
  WarmStart unbounded{first.anchor_node, first.camera};
  ASSERT_TRUE(Reconstruct(options, model, frames[1], &r, &unbounded));
  EXPECT_EQ(r.search, SearchKind::kWarm);
  options.warm_fallback = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(Reconstruct(options, model, frames[1], &r, &strict));
  EXPECT_EQ(r.search, SearchKind::kWarm);
}

TEST(WarmStart, ParallelRunsGiveTheSameResult) {
  const ReconstructionModel& model = test::SyntheticModel();
  WeakPerspectiveCamera camera;
  const std::vector<Observation> frames = WalkSequence(4, &camera);
  ReconstructOptions serial = DefaultOptions();
  serial.max_hypotheses = 5;
  ReconstructOptions parallel = serial;
  parallel.parallel_runs = true;
  RunInArena(2, [&] {
    for (const Observation& o : frames) {
      ReconstructResult a, b;
      ASSERT_EQ(Reconstruct(serial, model, o, &a), Reconstruct(parallel, model, o, &b));
      EXPECT_EQ(a.joints_in_model, b.joints_in_model);
      EXPECT_EQ(a.camera.rotation, b.camera.rotation);
      EXPECT_EQ(a.score, b.score);
      EXPECT_EQ(a.pmp_runs, b.pmp_runs);
      ASSERT_EQ(a.hypotheses.size(), b.hypotheses.size());
      for (size_t h = 0; h < a.hypotheses.size(); ++h) EXPECT_EQ(a.hypotheses[h].score, b.hypotheses[h].score);
    }
  });
}

TEST(WarmStart, OptionsAreChecked) {
  std::string why;
  ReconstructOptions o;
  EXPECT_FALSE(ReconstructOptionsForMethod("default:warm_anchors=-1", &o, &why));
  EXPECT_NE(why.find("warm_anchor_candidates"), std::string::npos) << why;
  EXPECT_FALSE(ReconstructOptionsForMethod("default:warm_free=-2", &o, &why));
  EXPECT_FALSE(ReconstructOptionsForMethod("default:warm_other_free=-1", &o, &why));
  EXPECT_FALSE(ReconstructOptionsForMethod("default:warm_fallback=abc", &o, &why));
  EXPECT_TRUE(ReconstructOptionsForMethod("default:warm_fallback=inf", &o, &why)) << why;
  EXPECT_TRUE(std::isinf(o.warm_fallback));
  EXPECT_TRUE(ReconstructOptionsForMethod("default:warm_both=0:warm_other_anchors=1", &o, &why)) << why;
  EXPECT_FALSE(o.warm_both_torso_cameras);
}

}  // namespace
}  // namespace plcr
