// Track association for untracked keypoint input (OpenPose, AlphaPose without
// PoseFlow): frame by frame, the live tracks (each by its last seen
// detection) are matched to the frame's detections by min-cost assignment
// (Kuhn-Munkres) on a normalized 2D distance; unmatched detections start new
// tracks and tracks unseen for too long die.
#pragma once

#include "skeleton/keypoints_2d.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace plcr {

struct TrackingOptions {
  double max_cost = 0.5;      // a match's cost (mean joint distance / body size) must be below this
  int max_gap = 10;           // frame indices a track survives unseen; unseen for more, it dies
  int min_common_joints = 3;  // a match needs at least this many joints observed in both detections
  // CleanTracks: a track that ends is continued by one that starts at most
  // stitch_max_gap frame indices later where its first detection matches the
  // other's last (cost below stitch_max_cost, box heights within 1.5x of each
  // other); 0 = no stitching.
  int stitch_max_gap = 50;
  double stitch_max_cost = 0.75;
  // Then tracks of fewer detections than this are dropped (never all of a
  // short sequence: the bound is at most the number of keypoint frames).
  int min_track_frames = 5;
  // OnlineTracker only (a stream sets them; 0 = no cap): at most this many
  // tracks in all, and at most max_live_tracks alive at once; a detection
  // that would start a track beyond either cap gets track -1 (the caller
  // drops it) and is counted in TrackingSummary::capped_detections.
  int max_tracks = 0;
  int max_live_tracks = 0;
  bool Check(std::string* error) const;
};

struct TrackingSummary {
  int tracks = 0;              // distinct track ids in the sequence
  int births = 0;              // tracks started by AssignTracks (0 for an already tracked sequence)
  int deaths = 0;              // tracks that died (unseen for more than max_gap frame indices) before the end
  int stitched = 0;            // CleanTracks: tracks joined to an earlier one
  int dropped_tracks = 0;      // CleanTracks: tracks shorter than min_track_frames, removed
  int dropped_detections = 0;  // their detections (a stream: also the poor and the capped detections below)
  // A stream: detections dropped before tracking, too poor to reconstruct
  // (fewer observed joints than the method needs), and detections refused a
  // new track by TrackingOptions::max_tracks / max_live_tracks.
  int poor_detections = 0;
  int capped_detections = 0;
};

// Assigns Detection::track for every detection of every frame, in frame
// order. Cost of a (track, detection) pair = the mean over the joints
// observed in both of their 2D distance, divided by the diagonal of the union
// of their boxes; pairs with fewer than min_common_joints common joints or a
// cost >= max_cost are never matched. Unmatched detections start new tracks,
// ids 0, 1, 2, ... in order of birth (within a frame, in people[] order). A
// sequence with sequence->tracked (ids from the file) is left as it is; the
// summary then only counts its ids. sequence->tracked is not changed.
// Throws OptionError when options.Check fails.
TrackingSummary AssignTracks(KeypointSequence* sequence, const TrackingOptions& options);

// AssignTracks one frame at a time, as the frames arrive (a stream): it keeps
// only the live tracks, each by a copy of its last detection, so memory does
// not grow with the stream. AssignTracks runs on it, so the ids are the same
// as over the whole sequence. Throws OptionError when options.Check fails.
//
// With stitch (a stream, where CleanTracks cannot look ahead), a detection
// left unmatched is first offered to the tracks not matched in this frame
// that were last seen at most options.stitch_max_gap frame indices before
// (alive or dead), by CleanTracks' test (its first detection against the
// track's last: cost below stitch_max_cost, box heights within 1.5x of each
// other), cheapest pairs first: it continues that track's id (counted in
// summary().stitched) instead of starting a new one.
class OnlineTracker {
 public:
  explicit OnlineTracker(const TrackingOptions& options, bool stitch = false);
  // Sets frame->people[*].track (-1: refused by a cap, see TrackingOptions).
  // Frame numbers must increase from one call to the next (a bug otherwise:
  // std::invalid_argument).
  void Assign(KeypointFrame* frame);
  // The ids that can never be given again (dead, and past the stitching
  // window), since the last call: their tracks are finished.
  std::vector<int> TakeRetired();
  // births, deaths, stitched and tracks (the ids given so far) up to the last frame.
  const TrackingSummary& summary() const { return summary_; }
  int live_tracks() const { return static_cast<int>(live_.size()); }

 private:
  struct LiveTrack {
    int id = 0;
    int last_frame = 0;
    Detection last;
  };
  // The unmatched detections of frame (matched[d] == 0) continuing tracks of
  // candidates (not matched this frame); sets matched[d] and the track ids.
  void StitchAtBirth(KeypointFrame* frame, std::vector<char>* matched, std::vector<LiveTrack*> candidates);

  TrackingOptions options_;
  bool stitch_ = false;
  std::vector<LiveTrack> live_;
  std::vector<LiveTrack> dead_;  // with stitch: died at most stitch_max_gap frame indices ago
  int last_frame_ = -1;
  TrackingSummary summary_;
  std::vector<int> retired_;
};

// After AssignTracks (untracked input only; ids from the file are left
// alone): stitches tracks across gaps longer than max_gap, drops the short
// ones (their detections are removed from the frames), and renumbers the
// tracks 0, 1, ... in order of their first frame. Updates summary->tracks,
// stitched, dropped_tracks, dropped_detections.
void CleanTracks(KeypointSequence* sequence, const TrackingOptions& options, TrackingSummary* summary);

// The matching cost AssignTracks uses, or +infinity when the two share fewer
// than min_common_joints observed joints.
double TrackMatchCost(const Detection& a, const Detection& b, int min_common_joints);

// Min-cost assignment (Kuhn-Munkres, O(n^2 m) for n = min(rows, cols)) of a
// rectangular matrix of finite costs: result[row] = its column, -1 when the
// row is unassigned (only when rows > cols). Exposed for tests.
std::vector<int> HungarianAssign(const Eigen::MatrixXd& cost);

}  // namespace plcr
