#include "pipeline/temporal_choice.h"

#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace plcr {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The motion cost between two readings of consecutive frames, before the weight.
double MotionCost(const JointPositions& a, const JointPositions& b, double dt) {
  const double norm2 = 0.5 * (a.squaredNorm() + b.squaredNorm());
  if (!(norm2 > 0)) return 0;
  return (a - b).squaredNorm() / norm2 / (30.0 * dt);
}

int ArgMin(const std::vector<double>& v) {
  return v.empty() ? -1 : static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
}

}  // namespace

bool TemporalChoiceOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (hypotheses < 1) return fail(fmt::format("hypotheses must be >= 1, got {}", hypotheses));
  if (!(motion_weight >= 0 && std::isfinite(motion_weight)))
    return fail(fmt::format("motion_weight must be >= 0 and finite, got {}", motion_weight));
  if (lag < 0) return fail(fmt::format("lag must be >= 0, got {}", lag));
  return true;
}

TemporalChooser::TemporalChooser(const TemporalChoiceOptions& options) : options_(options) {
  std::string why;
  if (!options_.Check(&why)) throw OptionError("temporal choice options", why);
}

void TemporalChooser::Forward(Frame* frame, const Frame* previous, double dt) const {
  const size_t n = frame->candidates.size();
  frame->cost.assign(n, kInf);
  frame->back.assign(n, -1);
  if (n == 0) return;
  double best = kInf;
  for (const TemporalCandidate& c : frame->candidates) best = std::min(best, c.score);
  for (size_t i = 0; i < n; ++i) {
    const double score = frame->candidates[i].score;
    const double unary = std::isfinite(score) && std::isfinite(best) ? score - best : 0;
    if (!previous || previous->candidates.empty()) {
      frame->cost[i] = unary;
      continue;
    }
    for (size_t j = 0; j < previous->candidates.size(); ++j) {
      if (!std::isfinite(previous->cost[j])) continue;
      const double c = previous->cost[j] + unary +
                       options_.motion_weight *
                           MotionCost(frame->candidates[i].joints_in_view, previous->candidates[j].joints_in_view, dt);
      if (c < frame->cost[i]) {
        frame->cost[i] = c;
        frame->back[i] = static_cast<int>(j);
      }
    }
  }
}

void TemporalChooser::Push(std::vector<TemporalCandidate> candidates, double dt) {
  Frame frame;
  frame.candidates = std::move(candidates);
  if (frame.candidates.size() > static_cast<size_t>(options_.hypotheses)) frame.candidates.resize(options_.hypotheses);
  frame.dt = dt > 0 ? dt : 1.0 / 30;
  const Frame* previous = !frames_.empty() ? &frames_.back() : (has_previous_ ? &previous_ : nullptr);
  Forward(&frame, previous, frame.dt);
  frames_.push_back(std::move(frame));
  const size_t undecided = static_cast<size_t>(std::count_if(frames_.begin(), frames_.end(), [](const Frame& f) { return f.choice == -2; }));
  if (undecided > static_cast<size_t>(options_.lag)) Decide(frames_.size() - 1 - static_cast<size_t>(options_.lag));
}

void TemporalChooser::Finish() {
  if (!frames_.empty()) Decide(frames_.size() - 1);
}

void TemporalChooser::Decide(size_t upto) {
  // Backtrack from the newest frame; an empty frame ends a chain, and the
  // chain before it is backtracked from its own last frame.
  int current = -1;
  bool chain = false;
  for (size_t k = frames_.size(); k-- > 0;) {
    Frame& f = frames_[k];
    if (f.candidates.empty()) {
      chain = false;
      if (k <= upto) f.choice = -1;
      continue;
    }
    if (!chain) {
      current = ArgMin(f.cost);
      chain = true;
    }
    if (k <= upto && f.choice == -2) f.choice = current;
    if (f.choice >= 0) current = f.choice;  // an earlier decision holds the path
    current = f.back.empty() || current < 0 ? -1 : f.back[current];
    if (current < 0) chain = false;
  }
  // The decided frames are now fixed: the newest of them carries only its
  // choice forward, and the frames after it are recomputed from it.
  Frame& last = frames_[upto];
  if (last.choice >= 0) {
    for (size_t i = 0; i < last.cost.size(); ++i)
      if (static_cast<int>(i) != last.choice) last.cost[i] = kInf;
    for (size_t k = upto + 1; k < frames_.size(); ++k) Forward(&frames_[k], &frames_[k - 1], frames_[k].dt);
  }
}

bool TemporalChooser::Pop(int* choice) {
  if (frames_.empty() || frames_.front().choice == -2) return false;
  *choice = frames_.front().choice;
  previous_ = std::move(frames_.front());
  has_previous_ = true;
  frames_.pop_front();
  return true;
}

std::vector<int> ChooseOverTrack(const TemporalChoiceOptions& options,
                                 const std::vector<std::vector<TemporalCandidate>>& frames, double dt) {
  TemporalChoiceOptions offline = options;
  offline.lag = static_cast<int>(frames.size());
  TemporalChooser chooser(offline);
  std::vector<int> choices;
  choices.reserve(frames.size());
  for (const auto& f : frames) chooser.Push(f, dt);
  chooser.Finish();
  int c;
  while (chooser.Pop(&c)) choices.push_back(c);
  return choices;
}

}  // namespace plcr
