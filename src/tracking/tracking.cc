#include "tracking/tracking.h"

#include "util/option_names.h"
#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace plcr {

bool TrackingOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(max_cost > 0 && std::isfinite(max_cost)))
    return fail(fmt::format("{} must be > 0 and finite, got {}", OptionName("tracking.max_cost"), max_cost));
  if (max_gap < 0) return fail(fmt::format("{} must be >= 0, got {}", OptionName("tracking.max_gap"), max_gap));
  if (min_common_joints < 1 || min_common_joints > kNumJoints)
    return fail(fmt::format("{} must be in [1, {}], got {}", OptionName("tracking.min_common_joints"), kNumJoints,
                            min_common_joints));
  if (stitch_max_gap < 0)
    return fail(fmt::format("{} must be >= 0, got {}", OptionName("tracking.stitch_max_gap"), stitch_max_gap));
  if (!(stitch_max_cost > 0 && std::isfinite(stitch_max_cost)))
    return fail(
        fmt::format("{} must be > 0 and finite, got {}", OptionName("tracking.stitch_max_cost"), stitch_max_cost));
  if (min_track_frames < 1)
    return fail(fmt::format("{} must be >= 1, got {}", OptionName("tracking.min_track_frames"), min_track_frames));
  if (max_tracks < 0)
    return fail(fmt::format("{} must be >= 0 (0 = no cap), got {}", OptionName("tracking.max_tracks"), max_tracks));
  if (max_live_tracks < 0)
    return fail(
        fmt::format("{} must be >= 0 (0 = no cap), got {}", OptionName("tracking.max_live_tracks"), max_live_tracks));
  return true;
}

std::vector<int> HungarianAssign(const Eigen::MatrixXd& cost) {
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  std::vector<int> result(rows, -1);
  if (rows == 0 || cols == 0) return result;
  PLCR_CHECK_MSG(cost.allFinite(), "HungarianAssign needs finite costs");
  // Work on a with n <= m rows: every row of a gets a column.
  const bool transposed = rows > cols;
  const Eigen::MatrixXd a = transposed ? Eigen::MatrixXd(cost.transpose()) : cost;
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(a.cols());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Potentials u (rows), v (columns); p[j] = row (1-based) matched to column
  // j, p[0] the row being inserted; way[j] = previous column on the path.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (reduced < minv[j]) {
          minv[j] = reduced;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      PLCR_CHECK(j1 != 0);
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // augment along the path
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    if (p[j] == 0) continue;
    if (transposed) {
      result[j - 1] = p[j] - 1;
    } else {
      result[p[j] - 1] = j - 1;
    }
  }
  return result;
}

double TrackMatchCost(const Detection& a, const Detection& b, int min_common_joints) {
  int common = 0;
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!(a.observation.weights[j] > 0 && b.observation.weights[j] > 0)) continue;
    sum += (a.observation.keypoints_in_image.col(j) - b.observation.keypoints_in_image.col(j)).norm();
    ++common;
  }
  if (common < min_common_joints || common == 0) return std::numeric_limits<double>::infinity();
  const Eigen::AlignedBox2d box = ObservedBox(a.observation).merged(ObservedBox(b.observation));
  constexpr double kMinSize = 1e-9;  // all joints of both on one point: distance 0 gives cost 0
  const double size = std::max(box.diagonal().norm(), kMinSize);
  return sum / common / size;
}

TrackingSummary AssignTracks(KeypointSequence* sequence, const TrackingOptions& options) {
  PLCR_CHECK(sequence != nullptr);
  std::string why;
  if (!options.Check(&why)) throw OptionError("tracking options", why);
  TrackingSummary summary;
  if (sequence->tracked) {
    std::set<int> ids;
    for (const KeypointFrame& f : sequence->frames)
      for (const Detection& d : f.people) ids.insert(d.track);
    summary.tracks = static_cast<int>(ids.size());
    return summary;
  }
  OnlineTracker tracker(options);
  for (KeypointFrame& frame : sequence->frames) tracker.Assign(&frame);
  return tracker.summary();
}

OnlineTracker::OnlineTracker(const TrackingOptions& options, bool stitch)
    : options_(options), stitch_(stitch && options.stitch_max_gap > 0) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("tracking options", why);
}

void OnlineTracker::Assign(KeypointFrame* frame) {
  PLCR_CHECK(frame != nullptr);
  if (frame->frame <= last_frame_)
    throw std::invalid_argument(fmt::format("OnlineTracker: frame {} after frame {}", frame->frame, last_frame_));
  last_frame_ = frame->frame;
  // Tracks unseen for more than max_gap frame indices die: moved to the end,
  // intact (std::remove_if would leave unspecified elements there, and those
  // went to dead_: copies of live tracks, whose ids a stitch then reused),
  // the live ones in their order.
  const auto dead = std::stable_partition(live_.begin(), live_.end(), [&](const LiveTrack& t) {
    return static_cast<int64_t>(frame->frame) - t.last_frame - 1 <= options_.max_gap;
  });
  summary_.deaths += static_cast<int>(live_.end() - dead);
  if (stitch_) {
    std::move(dead, live_.end(), std::back_inserter(dead_));
    const auto gone = std::stable_partition(dead_.begin(), dead_.end(), [&](const LiveTrack& t) {
      return static_cast<int64_t>(frame->frame) - t.last_frame - 1 <= options_.stitch_max_gap;
    });
    for (auto it = gone; it != dead_.end(); ++it) retired_.push_back(it->id);
    dead_.erase(gone, dead_.end());
  } else {
    for (auto it = dead; it != live_.end(); ++it) retired_.push_back(it->id);
  }
  live_.erase(dead, live_.end());

  const int num_tracks = static_cast<int>(live_.size());
  const int num_people = static_cast<int>(frame->people.size());
  std::vector<char> matched(num_people, 0);
  std::vector<char> track_matched(num_tracks, 0);
  if (num_tracks > 0 && num_people > 0) {
    // Pairs that may not match cost max_cost, which is never accepted: the
    // assignment then minimizes (matched costs) + max_cost * (unmatched).
    Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(num_tracks, num_people, options_.max_cost);
    Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> allowed =
        Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(num_tracks, num_people, false);
    for (int t = 0; t < num_tracks; ++t) {
      for (int d = 0; d < num_people; ++d) {
        const double c = TrackMatchCost(live_[t].last, frame->people[d], options_.min_common_joints);
        if (c < options_.max_cost) {
          cost(t, d) = c;
          allowed(t, d) = true;
        }
      }
    }
    const std::vector<int> assignment = HungarianAssign(cost);
    for (int t = 0; t < num_tracks; ++t) {
      const int d = assignment[t];
      if (d < 0 || !allowed(t, d)) continue;
      frame->people[d].track = live_[t].id;
      live_[t].last = frame->people[d];
      live_[t].last_frame = frame->frame;
      matched[d] = 1;
      track_matched[t] = 1;
    }
  }
  if (stitch_ && std::count(matched.begin(), matched.end(), 0) > 0) {
    std::vector<LiveTrack*> candidates;
    for (int t = 0; t < num_tracks; ++t)
      if (!track_matched[t] && static_cast<int64_t>(frame->frame) - live_[t].last_frame - 1 <= options_.stitch_max_gap)
        candidates.push_back(&live_[t]);
    for (LiveTrack& t : dead_) candidates.push_back(&t);
    StitchAtBirth(frame, &matched, std::move(candidates));
  }
  for (int d = 0; d < num_people; ++d) {
    if (matched[d]) continue;
    if ((options_.max_tracks > 0 && summary_.tracks >= options_.max_tracks) ||
        (options_.max_live_tracks > 0 && static_cast<int>(live_.size()) >= options_.max_live_tracks)) {
      frame->people[d].track = -1;
      ++summary_.capped_detections;
      continue;
    }
    frame->people[d].track = summary_.tracks;
    live_.push_back({summary_.tracks, frame->frame, frame->people[d]});
    ++summary_.tracks;
    ++summary_.births;
  }
}

std::vector<int> OnlineTracker::TakeRetired() { return std::exchange(retired_, {}); }

namespace {

// CleanTracks' test of a track's last detection against a later one's first:
// the cost, or +infinity when the two may not be stitched.
double StitchCost(const Detection& last, const Detection& first, const TrackingOptions& options) {
  const double ha = last.box.sizes().y(), hb = first.box.sizes().y();
  if (!(ha > 0 && hb > 0) || std::max(ha, hb) > 1.5 * std::min(ha, hb)) return std::numeric_limits<double>::infinity();
  const double cost = TrackMatchCost(last, first, options.min_common_joints);
  return cost < options.stitch_max_cost ? cost : std::numeric_limits<double>::infinity();
}

}  // namespace

void OnlineTracker::StitchAtBirth(KeypointFrame* frame, std::vector<char>* matched,
                                  std::vector<LiveTrack*> candidates) {
  struct Pair {
    double cost;
    int detection;
    size_t candidate;
  };
  std::vector<Pair> pairs;
  for (size_t c = 0; c < candidates.size(); ++c)
    for (int d = 0; d < static_cast<int>(frame->people.size()); ++d) {
      if ((*matched)[d]) continue;
      const double cost = StitchCost(candidates[c]->last, frame->people[d], options_);
      if (std::isfinite(cost)) pairs.push_back({cost, d, c});
    }
  // Cheapest first (ties: the earlier detection, then the older candidate), as CleanTracks.
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return std::tie(a.cost, a.detection, a.candidate) < std::tie(b.cost, b.detection, b.candidate);
  });
  std::vector<char> taken(candidates.size(), 0);
  std::set<int> revived;  // ids of dead tracks that live again
  for (const Pair& p : pairs) {
    if ((*matched)[p.detection] || taken[p.candidate]) continue;
    LiveTrack* t = candidates[p.candidate];
    frame->people[p.detection].track = t->id;
    t->last = frame->people[p.detection];
    t->last_frame = frame->frame;
    (*matched)[p.detection] = 1;
    taken[p.candidate] = 1;
    ++summary_.stitched;
    revived.insert(t->id);
  }
  // The dead tracks stitched live again (a live candidate is live already).
  for (auto it = dead_.begin(); it != dead_.end();) {
    if (revived.count(it->id)) {
      live_.push_back(std::move(*it));
      it = dead_.erase(it);
    } else {
      ++it;
    }
  }
}

void CleanTracks(KeypointSequence* sequence, const TrackingOptions& options, TrackingSummary* summary) {
  PLCR_CHECK(sequence != nullptr && summary != nullptr);
  std::string why;
  if (!options.Check(&why)) throw OptionError("tracking options", why);
  if (sequence->tracked) return;
  struct Span {
    int first_frame = 0, last_frame = 0, detections = 0;
    const Detection* first = nullptr;
    const Detection* last = nullptr;
  };
  std::map<int, Span> spans;
  for (const KeypointFrame& f : sequence->frames)
    for (const Detection& d : f.people) {
      auto [it, inserted] = spans.try_emplace(d.track);
      Span& s = it->second;
      if (inserted) {
        s.first_frame = f.frame;
        s.first = &d;
      }
      s.last_frame = f.frame;
      s.last = &d;
      ++s.detections;
    }
  // Stitching: candidate (earlier, later) pairs, cheapest first; each track
  // gets at most one successor and one predecessor.
  std::map<int, int> successor, predecessor;
  if (options.stitch_max_gap > 0) {
    struct Candidate {
      double cost;
      int from, to;
    };
    std::vector<Candidate> candidates;
    for (const auto& [a, sa] : spans)
      for (const auto& [b, sb] : spans) {
        const int64_t gap = int64_t{sb.first_frame} - sa.last_frame - 1;
        if (a == b || gap < 0 || gap > options.stitch_max_gap) continue;
        const double cost = StitchCost(*sa.last, *sb.first, options);
        if (std::isfinite(cost)) candidates.push_back({cost, a, b});
      }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
      return x.cost != y.cost ? x.cost < y.cost : std::tie(x.from, x.to) < std::tie(y.from, y.to);
    });
    for (const Candidate& c : candidates) {
      if (successor.count(c.from) || predecessor.count(c.to)) continue;
      successor[c.from] = c.to;
      predecessor[c.to] = c.from;
      ++summary->stitched;
    }
  }
  // Chains: every track to the first of its chain; a chain's length.
  std::map<int, int> head;
  std::map<int, int> chain_detections;
  for (const auto& [id, s] : spans) {
    if (predecessor.count(id)) continue;
    for (int t = id;;) {
      head[t] = id;
      chain_detections[id] += spans[t].detections;
      const auto next = successor.find(t);
      if (next == successor.end()) break;
      t = next->second;
    }
  }
  const int min_frames =
      std::min<int>(options.min_track_frames, std::max<int>(1, static_cast<int>(sequence->frames.size())));
  // New ids in order of the chains' first frames (spans is ordered by id = birth order).
  std::map<int, int> new_id;
  std::vector<std::pair<int, int>> order;  // (first frame, head)
  for (const auto& [h, n] : chain_detections) {
    if (n < min_frames) {
      ++summary->dropped_tracks;
      summary->dropped_detections += n;
      continue;
    }
    order.emplace_back(spans[h].first_frame, h);
  }
  std::sort(order.begin(), order.end());
  for (size_t i = 0; i < order.size(); ++i) new_id[order[i].second] = static_cast<int>(i);
  for (KeypointFrame& f : sequence->frames) {
    std::vector<Detection> kept;
    kept.reserve(f.people.size());
    for (Detection& d : f.people) {
      const auto id = new_id.find(head.at(d.track));
      if (id == new_id.end()) continue;
      d.track = id->second;
      kept.push_back(std::move(d));
    }
    f.people = std::move(kept);
  }
  summary->tracks = static_cast<int>(order.size());
}

}  // namespace plcr
