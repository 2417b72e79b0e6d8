#include "pipeline/keypoint_feed.h"

#include "util/limits.h"

#include <algorithm>

namespace plcr {

namespace {

TrackingOptions StreamTracking(TrackingOptions tracking, int max_tracks) {
  tracking.max_tracks = max_tracks;
  tracking.max_live_tracks = kMaxLiveTracks;
  return tracking;
}

}  // namespace

KeypointFeed::KeypointFeed(KeypointSequence sequence) : sequence_(std::move(sequence)) {
  frames_read_ = static_cast<int>(sequence_.frames.size());
  detections_ = sequence_.NumDetections();
  extent_ = sequence_.extent;
}

KeypointFeed::KeypointFeed(std::unique_ptr<KeypointStream> stream, const TrackingOptions& tracking, int track_delay,
                           int min_joints, int max_tracks)
    : stream_(std::move(stream)),
      tracker_(std::in_place, StreamTracking(tracking, max_tracks), /*stitch=*/true),
      track_delay_(track_delay),
      min_track_frames_(tracking.min_track_frames),
      min_joints_(min_joints),
      max_tracks_(max_tracks) {
  extent_.setEmpty();
}

KeypointFrame* KeypointFeed::Peek() {
  if (!stream_) return next_ < sequence_.frames.size() ? &sequence_.frames[next_] : nullptr;
  while (!ended_ && (window_.empty() || window_.back().frame - window_.front().frame < track_delay_)) {
    std::optional<KeypointFrame> f = stream_->Next();
    if (!f) {
      ended_ = true;
      break;
    }
    ++frames_read_;
    detections_ += static_cast<int>(f->people.size());
    DropPoorDetections(&*f);
    tracker_->Assign(&*f);
    // Refused a track by a cap: dropped (counted by the tracker).
    f->people.erase(std::remove_if(f->people.begin(), f->people.end(), [](const Detection& d) { return d.track < 0; }),
                    f->people.end());
    for (const int id : tracker_->TakeRetired()) retired_.emplace_back(f->frame, id);
    for (const Detection& d : f->people) {
      if (!d.box.isEmpty()) extent_.extend(d.box);
      if (track_delay_ > 0) ++seen_[d.track];
    }
    window_.push_back(std::move(*f));
  }
  if (window_.empty()) return nullptr;
  if (!front_filtered_) DropShortTracks(&window_.front());
  front_filtered_ = true;
  return &window_.front();
}

void KeypointFeed::Pop() {
  if (!stream_) {
    ++next_;
  } else if (!window_.empty()) {
    window_.pop_front();
    front_filtered_ = false;
  }
}

int KeypointFeed::CountFramesFrom(int first, int* first_beyond) const {
  int n = 0;
  *first_beyond = -1;
  auto count = [&](const KeypointFrame& f) {
    if (f.frame < first) return;
    if (*first_beyond < 0) *first_beyond = f.frame;
    ++n;
  };
  if (stream_) {
    for (const KeypointFrame& f : window_) count(f);
  } else {
    for (const KeypointFrame& f : sequence_.frames) count(f);
  }
  return n;
}

KeypointLayout KeypointFeed::layout() const {
  return stream_ ? stream_->layout().value_or(KeypointLayout::kBody25) : sequence_.layout;
}

TrackingSummary KeypointFeed::tracking(const TrackingSummary& offline) const {
  if (!tracker_) return offline;
  TrackingSummary s = tracker_->summary();
  if (track_delay_ > 0) {
    s.tracks = kept_tracks_;
    s.dropped_tracks = dropped_tracks_count_;
    s.dropped_detections = dropped_detections_;
  }
  s.poor_detections = poor_detections_;
  s.dropped_detections += poor_detections_ + s.capped_detections;
  return s;
}

std::vector<int> KeypointFeed::TakeRetired(int frame) {
  std::vector<int> out;
  while (!retired_.empty() && retired_.front().first <= frame) {
    const int id = retired_.front().second;
    retired_.pop_front();
    if (track_delay_ == 0) {
      out.push_back(id);
      continue;
    }
    seen_.erase(id);
    dropped_tracks_.erase(id);
    if (const auto it = new_id_.find(id); it != new_id_.end()) {
      out.push_back(it->second);
      new_id_.erase(it);
    }
  }
  return out;
}

// The frame's detections of tracks still short (fewer than
// min_track_frames_ detections seen) dropped; the others renumbered.
void KeypointFeed::DropShortTracks(KeypointFrame* frame) {
  if (track_delay_ == 0) return;
  std::vector<Detection> kept;
  for (Detection& d : frame->people) {
    if (seen_[d.track] < min_track_frames_) {
      if (dropped_tracks_.insert(d.track).second) ++dropped_tracks_count_;
      ++dropped_detections_;
      continue;
    }
    const auto [it, inserted] = new_id_.try_emplace(d.track, kept_tracks_);
    if (inserted) ++kept_tracks_;
    d.track = it->second;
    kept.push_back(std::move(d));
  }
  frame->people = std::move(kept);
}

// Detections too poor to reconstruct: dropped, counted.
void KeypointFeed::DropPoorDetections(KeypointFrame* frame) {
  const auto poor = std::remove_if(frame->people.begin(), frame->people.end(), [&](const Detection& d) {
    int observed = 0;
    for (int j = 0; j < kNumJoints; ++j) observed += d.observation.weights[j] > 0 ? 1 : 0;
    return observed < min_joints_;
  });
  poor_detections_ += static_cast<int>(frame->people.end() - poor);
  frame->people.erase(poor, frame->people.end());
}

}  // namespace plcr
