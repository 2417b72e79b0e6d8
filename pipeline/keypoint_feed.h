// The keypoint frames of a plcr video run, in frame order: a file read whole
// (tracked, stitched and cleaned over the whole sequence, as CleanTracks
// needs), or a stream (tracked online, frame by frame, as the frames arrive).
// The graph's source takes its frames from here.
#pragma once

#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "tracking/tracking.h"

#include <Eigen/Geometry>

#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>
#include <vector>

namespace plcr {

class KeypointFeed {
 public:
  // A file's frames, tracked already (AssignTracks, CleanTracks).
  explicit KeypointFeed(KeypointSequence sequence);
  // A stream, tracked online with stitching at birth (OnlineTracker); with
  // track_delay > 0 every frame waits until track_delay later frames have
  // come, and a detection whose track has fewer than
  // tracking.min_track_frames detections by then is dropped (the online
  // minimum track length), the kept tracks renumbered 0, 1, ... in order.
  //
  // Memory and files stay bounded whatever the detections: a detection with
  // fewer than min_joints observed joints (too few to reconstruct) is
  // dropped before tracking (it would start a track of its own every frame),
  // at most max_tracks tracks are started (0 = no cap) and at most
  // kMaxLiveTracks live at once; the detections refused are counted.
  KeypointFeed(std::unique_ptr<KeypointStream> stream, const TrackingOptions& tracking, int track_delay, int min_joints,
               int max_tracks);

  bool streaming() const { return stream_ != nullptr; }
  // A file's frames (empty for a stream).
  const KeypointSequence& sequence() const { return sequence_; }
  const KeypointStream* stream() const { return stream_.get(); }

  // The next frame (nullptr at the end); on a stream, waits for it.
  KeypointFrame* Peek();
  // Moves past the frame Peek() returned.
  void Pop();
  // Keypoint frames at or after first, and the first of them (-1: none): on
  // a file, all of them (also those already visited); on a stream, only
  // those read ahead (reading on would wait for a producer that may never stop).
  int CountFramesFrom(int first, int* first_beyond) const;
  // A stream's layout once its first person came (BODY_25 before).
  KeypointLayout layout() const;
  int frames_read() const { return frames_read_; }
  int detections() const { return detections_; }
  // The detections' boxes so far (a file: all of them).
  const Eigen::AlignedBox2d& extent() const { return extent_; }
  // The online tracker's counts (a stream), else `offline` (those of AssignTracks + CleanTracks).
  TrackingSummary tracking(const TrackingSummary& offline) const;
  // The output ids of the tracks finished (they have no detection from
  // `frame` on) as of the keypoint frame `frame`, each once; their
  // bookkeeping here is forgotten.
  std::vector<int> TakeRetired(int frame);
  int max_tracks() const { return max_tracks_; }

 private:
  void DropShortTracks(KeypointFrame* frame);
  void DropPoorDetections(KeypointFrame* frame);

  KeypointSequence sequence_;
  size_t next_ = 0;
  std::unique_ptr<KeypointStream> stream_;
  std::optional<OnlineTracker> tracker_;
  std::deque<KeypointFrame> window_;  // read, tracked, not yet taken
  bool front_filtered_ = false;
  bool ended_ = false;
  int track_delay_ = 0, min_track_frames_ = 1;
  // Online minimum track length, per tracker id of a track not yet finished:
  // detections so far, the output id (in order of the first detection kept),
  // dropped; their counts over all tracks.
  std::map<int, int> seen_;
  std::map<int, int> new_id_;
  std::set<int> dropped_tracks_;
  int kept_tracks_ = 0, dropped_tracks_count_ = 0;
  int dropped_detections_ = 0;
  int min_joints_ = 0, poor_detections_ = 0, max_tracks_ = 0;
  std::deque<std::pair<int, int>> retired_;  // (keypoint frame, tracker id) of the tracks finished there
  int frames_read_ = 0, detections_ = 0;
  Eigen::AlignedBox2d extent_;
};

}  // namespace plcr
