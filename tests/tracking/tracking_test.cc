// Tests of track association: the Kuhn-Munkres assignment against brute
// force, synthetic walkers (crossing, shuffled people[], gaps, leaving). On a
// real untracked AlphaPose file (read by io): tests/pipeline/tracking_files_test.cc.
#include "tracking/tracking.h"

#include "util/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace plcr {
namespace {

// The cost of an assignment (rows to columns, -1 = none).
double AssignmentCost(const Eigen::MatrixXd& cost, const std::vector<int>& assignment) {
  double total = 0;
  for (size_t r = 0; r < assignment.size(); ++r)
    if (assignment[r] >= 0) total += cost(static_cast<int>(r), assignment[r]);
  return total;
}

// The minimum over all assignments of min(rows, cols) pairs, by enumerating
// every permutation of the longer side.
double BruteForceMinCost(const Eigen::MatrixXd& cost) {
  const bool transposed = cost.rows() > cost.cols();
  const Eigen::MatrixXd a = transposed ? Eigen::MatrixXd(cost.transpose()) : cost;
  std::vector<int> perm(a.cols());
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double total = 0;
    for (int r = 0; r < a.rows(); ++r) total += a(r, perm[r]);
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

void ExpectValidAssignment(const Eigen::MatrixXd& cost, const std::vector<int>& assignment) {
  ASSERT_EQ(assignment.size(), static_cast<size_t>(cost.rows()));
  std::set<int> used;
  int assigned = 0;
  for (int c : assignment) {
    if (c < 0) continue;
    EXPECT_LT(c, cost.cols());
    EXPECT_TRUE(used.insert(c).second) << "column " << c << " assigned twice";
    ++assigned;
  }
  EXPECT_EQ(assigned, std::min(cost.rows(), cost.cols()));
}

TEST(Hungarian, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(0, 10);
  for (const auto& [rows, cols] : std::vector<std::pair<int, int>>{{5, 5}, {4, 6}, {6, 4}, {1, 5}, {3, 1}}) {
    for (int trial = 0; trial < 40; ++trial) {
      Eigen::MatrixXd cost(rows, cols);
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
          cost(r, c) = trial % 4 == 3 ? std::floor(uniform(rng) / 3) : uniform(rng);  // ties too
      const std::vector<int> assignment = HungarianAssign(cost);
      ExpectValidAssignment(cost, assignment);
      EXPECT_NEAR(AssignmentCost(cost, assignment), BruteForceMinCost(cost), 1e-9)
          << rows << "x" << cols << " trial " << trial << "\n"
          << cost;
    }
  }
}

TEST(Hungarian, SmallCasesAndEmpty) {
  EXPECT_TRUE(HungarianAssign(Eigen::MatrixXd(0, 3)).empty());
  EXPECT_EQ(HungarianAssign(Eigen::MatrixXd(2, 0)), (std::vector<int>{-1, -1}));
  Eigen::MatrixXd cost(2, 2);
  cost << 1, 0, 0, 1;
  EXPECT_EQ(HungarianAssign(cost), (std::vector<int>{1, 0}));
  Eigen::MatrixXd tall(3, 2);  // rows 0 and 2 want column 0; row 1 takes column 1
  tall << 0, 5, 9, 1, 1, 9;
  EXPECT_EQ(HungarianAssign(tall), (std::vector<int>{0, 1, -1}));
  // Greedy would take (0, 0) = 1 and be forced into (1, 1) = 10; optimal is 2 + 2.
  Eigen::MatrixXd greedy(2, 2);
  greedy << 1, 2, 2, 10;
  EXPECT_EQ(HungarianAssign(greedy), (std::vector<int>{1, 0}));
}

// A standing stick figure of height ~ 170 * scale px, waist at (x, y).
Detection Walker(double x, double y, double scale, double jitter = 0, std::mt19937* rng = nullptr) {
  static const double kOffsets[kNumJoints][2] = {{0, 0},     {0, -20},   {0, -40},
                                                 {0, -60},   {0, -75},   {0, -90},   // waist ... head_top
                                                 {-20, -55}, {-25, -30}, {-27, -5},  // right arm
                                                 {20, -55},  {25, -30},  {27, -5},   // left arm
                                                 {-10, 0},   {-11, 40},  {-12, 80},  // right leg
                                                 {10, 0},    {11, 40},   {12, 80}};  // left leg
  std::normal_distribution<double> noise(0, jitter);
  Detection d;
  for (int j = 0; j < kNumJoints; ++j) {
    double nx = 0, ny = 0;
    if (rng && jitter > 0) nx = noise(*rng), ny = noise(*rng);
    d.observation.keypoints_in_image.col(j) << x + scale * kOffsets[j][0] + nx, y + scale * kOffsets[j][1] + ny;
    d.observation.weights[j] = 0.9;
  }
  d.box = ObservedBox(d.observation);
  return d;
}

// Maps each person's true label to the set of track ids it got.
using LabelTracks = std::map<int, std::set<int>>;

TEST(Tracking, TwoWalkersCrossWithShuffledOrderAndAGap) {
  // A walks right, B (a little farther away: higher in the image, smaller)
  // walks left; they pass each other around frame 20. B is missing in frames
  // 23-25. people[] is shuffled every frame.
  KeypointSequence s;
  std::vector<std::vector<int>> labels;  // per frame, the true label of people[i]
  std::mt19937 rng(3);
  for (int f = 0; f < 40; ++f) {
    KeypointFrame frame;
    frame.frame = 100 + f;
    std::vector<std::pair<int, Detection>> people;
    people.push_back({0, Walker(100 + 10.0 * f, 300, 1.0, 1.5, &rng)});
    if (f < 23 || f > 25) people.push_back({1, Walker(500 - 10.0 * f, 270, 0.85, 1.5, &rng)});
    std::shuffle(people.begin(), people.end(), rng);
    std::vector<int> frame_labels;
    for (auto& [label, d] : people) {
      frame_labels.push_back(label);
      frame.people.push_back(std::move(d));
    }
    labels.push_back(frame_labels);
    s.frames.push_back(std::move(frame));
  }
  const TrackingSummary summary = AssignTracks(&s, {});
  LabelTracks tracks;
  for (size_t f = 0; f < s.frames.size(); ++f)
    for (size_t i = 0; i < s.frames[f].people.size(); ++i) tracks[labels[f][i]].insert(s.frames[f].people[i].track);
  ASSERT_EQ(tracks[0].size(), 1u) << "walker A changed id";
  ASSERT_EQ(tracks[1].size(), 1u) << "walker B changed id";
  EXPECT_NE(*tracks[0].begin(), *tracks[1].begin());
  EXPECT_EQ(summary.tracks, 2);
  EXPECT_EQ(summary.births, 2);
  EXPECT_EQ(summary.deaths, 0);
  // Ids in order of birth: frame 100's people in people[] order.
  EXPECT_EQ(s.frames[0].people[0].track, 0);
  EXPECT_EQ(s.frames[0].people[1].track, 1);
  EXPECT_FALSE(s.tracked);
}

// One walker standing still at frames `present` (frame indices), optionally
// with empty frames for the rest of 0..last.
KeypointSequence StandingPerson(const std::vector<int>& present, int last, bool empty_frames) {
  KeypointSequence s;
  for (int f = 0; f <= last; ++f) {
    const bool here = std::find(present.begin(), present.end(), f) != present.end();
    if (!here && !empty_frames) continue;
    KeypointFrame frame;
    frame.frame = f;
    if (here) frame.people.push_back(Walker(200, 200, 1.0));
    s.frames.push_back(std::move(frame));
  }
  return s;
}

std::vector<int> Range(int begin, int end) {
  std::vector<int> v(end - begin);
  std::iota(v.begin(), v.end(), begin);
  return v;
}

TEST(Tracking, LeavingForMoreThanMaxGapGivesANewId) {
  for (const bool empty_frames : {true, false}) {
    SCOPED_TRACE(empty_frames ? "gap as empty frames" : "gap as missing frame indices");
    TrackingOptions options;
    options.max_gap = 10;
    // Away for frames 10-20: 11 frame indices > max_gap, a new track.
    std::vector<int> present = Range(0, 10);
    for (int f : Range(21, 25)) present.push_back(f);
    KeypointSequence s = StandingPerson(present, 24, empty_frames);
    TrackingSummary summary = AssignTracks(&s, options);
    EXPECT_EQ(summary.tracks, 2);
    EXPECT_EQ(summary.births, 2);
    EXPECT_EQ(summary.deaths, 1);
    for (const KeypointFrame& f : s.frames)
      for (const Detection& d : f.people) EXPECT_EQ(d.track, f.frame < 10 ? 0 : 1) << "frame " << f.frame;

    // Away for frames 10-19: exactly max_gap, the same track.
    present = Range(0, 10);
    for (int f : Range(20, 25)) present.push_back(f);
    s = StandingPerson(present, 24, empty_frames);
    summary = AssignTracks(&s, options);
    EXPECT_EQ(summary.tracks, 1);
    EXPECT_EQ(summary.deaths, 0);
    for (const KeypointFrame& f : s.frames)
      for (const Detection& d : f.people) EXPECT_EQ(d.track, 0) << "frame " << f.frame;
  }
}

TEST(Tracking, CostGatesAndCommonJoints) {
  const Detection a = Walker(200, 200, 1.0);
  // Same place: cost 0. Moved 20 px: 20 / diagonal of the union box.
  EXPECT_NEAR(TrackMatchCost(a, a, 3), 0, 1e-12);
  const Detection b = Walker(220, 200, 1.0);
  const double diagonal = std::hypot(54 + 20, 170);
  EXPECT_NEAR(TrackMatchCost(a, b, 3), 20 / diagonal, 1e-12);
  // Only two joints in common: never matched with min_common_joints 3.
  Detection sparse = a;
  sparse.observation.weights.setZero();
  sparse.observation.weights[kNeck] = sparse.observation.weights[kWaist] = 1;
  sparse.box = ObservedBox(sparse.observation);
  EXPECT_TRUE(std::isinf(TrackMatchCost(a, sparse, 3)));
  EXPECT_NEAR(TrackMatchCost(a, sparse, 2), 0, 1e-12);
  // Everything on one point: the zero-size guard.
  Detection dot;
  dot.observation.keypoints_in_image.setConstant(5);
  EXPECT_EQ(TrackMatchCost(dot, dot, 3), 0);

  // A jump of one body diagonal in one frame is above max_cost: a new track.
  KeypointSequence s;
  s.frames.push_back({0, {a}});
  s.frames.push_back({1, {Walker(200 + diagonal, 200, 1.0)}});
  s.frames.push_back({2, {sparse}});
  const TrackingSummary summary = AssignTracks(&s, {});
  EXPECT_EQ(s.frames[0].people[0].track, 0);
  EXPECT_EQ(s.frames[1].people[0].track, 1);
  EXPECT_EQ(s.frames[2].people[0].track, 2);
  EXPECT_EQ(summary.tracks, 3);
}

TEST(Tracking, TrackedSequenceIsLeftAloneAndOptionsAreChecked) {
  KeypointSequence s;
  s.tracked = true;
  s.frames.push_back({0, {Walker(100, 100, 1), Walker(300, 100, 1)}});
  s.frames[0].people[0].track = 7;
  s.frames[0].people[1].track = 3;
  const TrackingSummary summary = AssignTracks(&s, {});
  EXPECT_EQ(s.frames[0].people[0].track, 7);
  EXPECT_EQ(s.frames[0].people[1].track, 3);
  EXPECT_EQ(summary.tracks, 2);
  EXPECT_EQ(summary.births, 0);

  std::string why;
  EXPECT_TRUE(TrackingOptions{}.Check(&why));
  EXPECT_FALSE((TrackingOptions{0.0, 10, 3}).Check(&why));
  EXPECT_NE(why.find("max_cost"), std::string::npos) << why;
  EXPECT_FALSE((TrackingOptions{0.5, -1, 3}).Check(&why));
  EXPECT_NE(why.find("max_gap"), std::string::npos) << why;
  EXPECT_FALSE((TrackingOptions{0.5, 10, 0}).Check(&why));
  EXPECT_NE(why.find("min_common_joints"), std::string::npos) << why;
  KeypointSequence untracked;
  EXPECT_THROW(AssignTracks(&untracked, TrackingOptions{0.5, 10, 19}), OptionError);
}

}  // namespace
}  // namespace plcr

namespace plcr {
namespace {

// Frames 0..last; in each, the walkers whose (first, last) frame span covers it, at (x, y).
struct Appearance {
  int first, last;
  double x, y, scale;
};
KeypointSequence Scene(const std::vector<Appearance>& people, int last) {
  KeypointSequence s;
  for (int f = 0; f <= last; ++f) {
    KeypointFrame frame;
    frame.frame = f;
    for (const Appearance& a : people)
      if (f >= a.first && f <= a.last) frame.people.push_back(Walker(a.x + 0.5 * (f - a.first), a.y, a.scale));
    s.frames.push_back(frame);
  }
  return s;
}

std::set<int> TracksIn(const KeypointSequence& s, int from, int to) {
  std::set<int> ids;
  for (const KeypointFrame& f : s.frames)
    if (f.frame >= from && f.frame <= to)
      for (const Detection& d : f.people) ids.insert(d.track);
  return ids;
}

// A person hidden for 30 frames (more than max_gap) comes back where they
// left: one track again. Another, far away, and a two-frame blip are not
// joined to it; the blip is dropped.
TEST(CleanTracks, StitchesAcrossLongGapsAndDropsBlips) {
  TrackingOptions options;                               // max_gap 10, stitch gap 50, min 5 frames
  KeypointSequence s = Scene({{0, 39, 100, 200, 1.0},    // person A, first part
                              {70, 99, 120, 200, 1.0},   // A again (moved 20 px while hidden)
                              {0, 99, 600, 200, 1.0},    // person B, all along, far away
                              {50, 51, 400, 500, 0.5}},  // a blip
                             99);
  TrackingSummary summary = AssignTracks(&s, options);
  EXPECT_EQ(summary.tracks, 4);
  CleanTracks(&s, options, &summary);
  EXPECT_EQ(summary.stitched, 1);
  EXPECT_EQ(summary.dropped_tracks, 1);
  EXPECT_EQ(summary.dropped_detections, 2);
  EXPECT_EQ(summary.tracks, 2);
  // Renumbered 0, 1 by first frame (A was born first in frame 0's order).
  EXPECT_EQ(TracksIn(s, 0, 99), (std::set<int>{0, 1}));
  for (const KeypointFrame& f : s.frames) {
    EXPECT_LE(f.people.size(), 2u) << "frame " << f.frame;
    for (const Detection& d : f.people) {
      const bool is_b = d.observation.keypoints_in_image(0, kWaist) > 500;
      EXPECT_EQ(d.track, is_b ? 1 : 0) << "frame " << f.frame;
    }
  }
}

TEST(CleanTracks, NotAcrossMoreThanTheStitchGapNorBetweenSizes) {
  TrackingOptions options;
  options.stitch_max_gap = 20;
  KeypointSequence s = Scene({{0, 39, 100, 200, 1.0}, {70, 99, 100, 200, 1.0}}, 99);  // 30 frames apart
  TrackingSummary summary = AssignTracks(&s, options);
  CleanTracks(&s, options, &summary);
  EXPECT_EQ(summary.stitched, 0);
  EXPECT_EQ(summary.tracks, 2);
  // The same place, twice the size: another person (nearer the camera).
  options.stitch_max_gap = 50;
  s = Scene({{0, 39, 100, 200, 1.0}, {70, 99, 100, 200, 2.0}}, 99);
  summary = AssignTracks(&s, options);
  CleanTracks(&s, options, &summary);
  EXPECT_EQ(summary.stitched, 0);
  EXPECT_EQ(summary.tracks, 2);
}

// A clip of 3 frames keeps its 3-frame track; ids from the file are left alone.
TEST(CleanTracks, ShortSequencesAndTrackedInputKeepTheirTracks) {
  TrackingOptions options;
  KeypointSequence s = Scene({{0, 2, 100, 200, 1.0}}, 2);
  TrackingSummary summary = AssignTracks(&s, options);
  CleanTracks(&s, options, &summary);
  EXPECT_EQ(summary.tracks, 1);
  EXPECT_EQ(summary.dropped_tracks, 0);
  s = Scene({{0, 1, 100, 200, 1.0}, {0, 39, 500, 200, 1.0}}, 39);
  for (KeypointFrame& f : s.frames)
    for (size_t k = 0; k < f.people.size(); ++k) f.people[k].track = static_cast<int>(7 + k);
  s.tracked = true;
  summary = TrackingSummary{};
  CleanTracks(&s, options, &summary);
  EXPECT_EQ(summary.dropped_tracks, 0);
  EXPECT_EQ(TracksIn(s, 0, 0), (std::set<int>{7, 8}));
  options.min_track_frames = 0;
  EXPECT_THROW(CleanTracks(&s, options, &summary), OptionError);
}

}  // namespace
}  // namespace plcr
