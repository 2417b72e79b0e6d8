// Readers of detectors whose output is not OpenPose's nor COCO's
// (docs/formats.md has each layout, its fields, units and joint table):
// MMPose's inferencer JSON (COCO-17, HALPE_26, COCO-WholeBody-133, Human3.6M-17),
// MediaPipe Pose's 33 landmarks and Ultralytics YOLO pose labels. MediaPipe
// and YOLO coordinates are fractions of the image: they are turned into
// pixels with KeypointReadOptions::image_width x image_height (an
// InputError when it is not given). Errors are InputErrors naming the file,
// the line or JSON field and what is wrong; limits as io/keypoints.h.
#pragma once

#include "io/keypoints.h"

#include <string>

namespace plcr {

// MMPose (mmpose/apis/inferencers, demo/*.py): a per-image file, a list of
// instances [{"keypoints": [[x, y], ...], "keypoint_scores": [...], "bbox"?,
// "bbox_score"?}, ...] (or {"predictions": [[instances]]}, the inferencer's
// result dict); a video's file, [{"frame_id": n, "instances": [...]}, ...];
// the demos' file, {"meta_info": {"dataset_name", ...}, "instance_info":
// [{"frame_id", "instances"}, ...]}. path is one of those files or a folder
// of per-image files (frame = the last number of the name, as for a single
// per-image file; 0 without one). The layout is set by the number of
// keypoints: 26 HALPE_26, 133 COCO-WholeBody (its body), 17 COCO-17 or
// Human3.6M-17 by meta_info (dataset_name "coco" or "h36m", else the name of
// keypoint 0: "nose" or "root") or options.layout; 17 keypoints without
// either are refused, as are the two disagreeing. Untracked.
KeypointSequence ReadMmpose(const std::string& path, const KeypointReadOptions& options);
// One MMPose file in memory (path names it in messages); a per-image one is frame `frame`.
KeypointSequence ParseMmpose(const std::string& text, const std::string& path, int frame,
                             const KeypointReadOptions& options);

// Ultralytics YOLO pose labels (predict with save_txt): a folder of
// `<name>_<n>.txt` files, one person a line: `class cx cy w h` then 17 COCO
// keypoints `x y visibility` (or `x y` without visibility), then the box
// confidence (save_conf) and the track id (tracking), each optional; all but
// class and the track id fractions of the image. Frame = n - 1: Ultralytics
// numbers a video's frames from 1 (a file numbered 0 is refused). class must
// be 0 (person). A line of 57 (40) numbers ends with a track id when every
// such line of the folder has a whole number >= 1 there, else a box
// confidence. Tracked when every line has a track id. path may be one .txt file.
KeypointSequence ReadYoloLabels(const std::string& path, const KeypointReadOptions& options);
// One label file in memory (path names it in messages) as frame `frame`.
KeypointSequence ParseYoloLabels(const std::string& text, const std::string& path, int frame,
                                 const KeypointReadOptions& options);

// MediaPipe Pose's 33 landmarks (x, y fractions of the image, z, visibility,
// presence): a frame is {"landmark": [33 landmarks]} (the legacy solution's
// NormalizedLandmarkList as protobuf's MessageToDict / MessageToJson write it:
// a field that is 0 is left out) or {"pose_landmarks": [[33 landmarks], ...]}
// (the Tasks API's PoseLandmarkerResult: a list per person); optional
// "frame". path is a folder of numbered per-frame .json files, a .json of
// one frame, a .json array of frames (frame = "frame", else the index), or a
// long .csv: frame,person?,landmark,x,y,z?,visibility,presence? (landmark =
// its index 0-32 or its name, "left_shoulder"). Confidence = visibility, the
// lower of visibility and presence when both are given. In a folder the
// frame is the number of the file name. Untracked.
KeypointSequence ReadMediapipe(const std::string& path, const KeypointReadOptions& options);
// One MediaPipe .json (a frame or an array of frames; a frame without
// "frame" in a one-frame file is frame `frame`), or a long CSV, in memory.
KeypointSequence ParseMediapipeJson(const std::string& text, const std::string& path, int frame,
                                    const KeypointReadOptions& options);
KeypointSequence ParseMediapipeCsv(const std::string& text, const std::string& path,
                                   const KeypointReadOptions& options);

}  // namespace plcr
