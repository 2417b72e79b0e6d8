// Temporal choice among a frame's readings: a single frame often has several
// plausible 3D poses (ReconstructResult::hypotheses); along a track the
// right ones follow each other smoothly. TemporalChooser picks one reading
// per frame by fixed-lag Viterbi: minimum over the track of
//   sum_t (score of the frame's pick - the frame's best score)
//   + motion_weight * sum_t |pose_t - pose_{t-1}|^2 / (mean |pose|^2) * (30 Hz * dt)^-1
// (poses root-relative in the view frame, so a depth flip of a limb costs
// what its motion would). A frame's choice is final `lag` frames later.
#pragma once

#include "skeleton/skeleton.h"

#include <deque>
#include <string>
#include <vector>

namespace plcr {

struct TemporalChoiceOptions {
  int hypotheses = 8;          // readings per frame to choose among
  double motion_weight = 4.0;  // weight of the frame-to-frame pose change against the single-frame score
  int lag = 8;                 // frames of look-ahead before a frame's choice is final (0 = none)
  bool Check(std::string* error) const;
};

// One reading of a frame.
struct TemporalCandidate {
  JointPositions joints_in_view = JointPositions::Zero();  // root-relative, camera rotation applied
  double score = 0;                                        // single-frame score, lower is better
};

class TemporalChooser {
 public:
  // Throws OptionError when options.Check fails.
  explicit TemporalChooser(const TemporalChoiceOptions& options);
  // The next frame's readings, dt seconds after the previous frame (<= 0:
  // 1/30 s). An empty frame (not reconstructed) ends the chain; the next
  // non-empty frame starts a new one.
  void Push(std::vector<TemporalCandidate> candidates, double dt);
  // All pushed frames become final (the end of the track).
  void Finish();
  // The oldest final frame's choice (index into its candidates, -1 for an
  // empty frame), in push order; false when no frame is final yet.
  bool Pop(int* choice);
  int pending() const { return static_cast<int>(frames_.size()); }

 private:
  struct Frame {
    std::vector<TemporalCandidate> candidates;
    std::vector<double> cost;      // best path cost ending at each candidate
    std::vector<int> back;         // the previous frame's candidate on that path (-1: chain start)
    int choice = -2;               // -2 = not final yet
    double dt = 0;
  };
  // frame's cost and back from the previous frame (nullptr: a chain start).
  void Forward(Frame* frame, const Frame* previous, double dt) const;
  void Decide(size_t upto);  // makes frames_[0..upto] final by backtracking from the newest frame
  TemporalChoiceOptions options_;
  std::deque<Frame> frames_;
  Frame previous_;  // the last popped frame, the predecessor when frames_ is empty
  bool has_previous_ = false;
};

// Offline: the choice for every frame of a whole track (Push all, Finish, Pop all).
std::vector<int> ChooseOverTrack(const TemporalChoiceOptions& options,
                                 const std::vector<std::vector<TemporalCandidate>>& frames, double dt);

}  // namespace plcr
