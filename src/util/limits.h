// The bounds plcr puts on its inputs, in one place (README "Bad inputs").
// Beyond them an input is refused (InputError: exit 2, naming the file, the
// line or byte, and the field) instead of wrapping a counter, running for
// hours or filling the memory or the disk.
#pragma once

#include <cstdint>

namespace plcr {

// Frame numbers of keypoint files (an OpenPose file name, a COCO image_id, the
// CSV's 'frame'): 0 to this (about 93 h at 30 fps).
inline constexpr int kMaxFrameNumber = 10'000'000;

// `plcr video` without --video visits (and with the overlay draws) every frame
// from the first keypoint frame to the last, and a track's BVH has a frame for
// every frame of its span: at most this many frames (about 9 h at 30 fps).
// With --no-video the frames without keypoints are skipped, and the gaps of a
// track cost no memory (only their BVH lines).
inline constexpr int kMaxFrameSpan = 1'000'000;

// A keypoint stream (plcr video --keypoints - or --follow) tracks at most this
// many people at once; a person who would start a track beyond it is dropped
// (counted). With --max-tracks (tracks in all) it keeps memory, open files and
// outputs bounded whatever the detections.
inline constexpr int kMaxLiveTracks = 100;

// Coordinates and confidences of keypoint files: |value| <= this.
inline constexpr double kMaxAbsKeypointValue = 1e7;

// The blank canvas of `plcr video` without --video: sized to a robust extent
// of the keypoints (outlying detections clipped, below), at most this.
inline constexpr int kMaxCanvasWidth = 3840;
inline constexpr int kMaxCanvasHeight = 2160;
// The robust extent, per axis: the largest observed keypoint coordinate that
// is at most q_hi + kCanvasFence * (q_hi - q_lo), q = these quantiles of all
// the observed keypoints' coordinates. The keypoints of a clip whose spread is
// normal lie within; a keypoint far outside all the others does not size the
// canvas of the whole clip (it is drawn clipped, and summary.json says
// "keypoints_outside_frame": true).
inline constexpr double kCanvasQuantileLow = 0.01;
inline constexpr double kCanvasQuantileHigh = 0.99;
inline constexpr double kCanvasFence = 2.0;

// The size of one keypoint file (a CSV, a COCO results JSON, each file of an
// OpenPose folder); pipes are read up to it, devices are refused.
inline constexpr int64_t kMaxKeypointFileBytes = int64_t{256} << 20;  // 256 MiB
// The size of the other input files (models, BVH, manifests).
inline constexpr int64_t kMaxInputFileBytes = int64_t{4} << 30;  // 4 GiB

}  // namespace plcr
