// Readers of 2D detector output into one sequence type: an OpenPose folder of
// per-frame JSON files (BODY_25, COCO-18, or HALPE_26 as RTMLib, Sports2D and
// Pose2Sim write it), a COCO results file (AlphaPose, MMPose; COCO-17), the
// long keypoint CSV of `plcr lift`, and (io/keypoints_detectors.h) MMPose's
// inferencer JSON, MediaPipe Pose landmarks and Ultralytics YOLO pose labels
// (docs/formats.md).
// Every detector's keypoints are mapped to the 18 plcr joints (README
// "Skeleton, frames and units") through one table per layout (keypoint_layouts.cc); joints a detector
// lacks (spine, chest) stay unobserved. Throws InputError naming the file,
// the byte offset or the field, and what is wrong. Every reader keeps to the
// limits of util/limits.h: frame numbers 0 to kMaxFrameNumber, values up to
// kMaxAbsKeypointValue, files of at most kMaxKeypointFileBytes (no devices).
#pragma once

#include "skeleton/keypoints_2d.h"
#include "skeleton/observation.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plcr {

// KeypointFormat, KeypointLayout and what the readers return (Detection,
// KeypointFrame, KeypointSequence, ConfidenceClamps): skeleton/keypoints_2d.h.

// The largest image side a normalized keypoint may be scaled to, pixels.
inline constexpr int kMaxKeypointImageSide = 65536;

struct KeypointReadOptions {
  double min_confidence = 0.05;  // a keypoint with a lower confidence is missing (weight 0)
  // The layout the file is in, when the file cannot say: MMPose's 17
  // keypoints are COCO-17 or Human3.6M-17 (kCoco17 or kH36m17). nullopt =
  // from the file alone (17 MMPose keypoints without meta_info are then
  // refused). Given, a file of another layout is an error.
  std::optional<KeypointLayout> layout;
  // The size of the images that normalized keypoints (MediaPipe, YOLO: x, y
  // in [0, 1]) are fractions of, pixels; 0 x 0 = not known (those formats are
  // then refused). Both 0, or both 1 to kMaxKeypointImageSide.
  int image_width = 0, image_height = 0;
  bool Check(std::string* error) const;
};

// "auto", "openpose", "coco", "csv", "mmpose", "mediapipe", "yolo".
std::string_view KeypointFormatName(KeypointFormat format);
// "body25", "coco18", "coco17", "plcr18", "halpe26", "wholebody133", "h36m17", "mediapipe33".
std::string_view KeypointLayoutName(KeypointLayout layout);
std::optional<KeypointFormat> KeypointFormatFromName(std::string_view name);
std::optional<KeypointLayout> KeypointLayoutFromName(std::string_view name);
// The names of every format (every layout), comma separated, for messages and help.
std::string KeypointFormatNames();
std::string KeypointLayoutNames();
// Number of keypoints of a detector's layout (25, 18, 17, 18, 26, 133, 17, 33).
int KeypointLayoutSize(KeypointLayout layout);
// True for the formats whose coordinates are fractions of the image (MediaPipe, YOLO).
bool KeypointFormatIsNormalized(KeypointFormat format);

// Maps a detector's keypoint array (x, y, c triples, `count` of them; count
// must be KeypointLayoutSize(layout)) to the 18 plcr joints through the
// layout's table. A keypoint is missing when c < min_confidence, when it is
// exactly 0, 0, 0 (OpenPose's "not found") or not finite. A joint made from
// two keypoints gets their midpoint and the lower confidence, and is missing
// when either is. Missing joints have weight 0 and position (0, 0).
Observation MapKeypoints(KeypointLayout layout, const double* xyc, int count, double min_confidence);

// A folder of OpenPose files `*_<12 digits>_keypoints.json` (other files are
// ignored); frame index = the number. Without any, the numbered `*.json`
// files (frame = the last run of digits of the name, as RTMLib, Sports2D and
// Pose2Sim name them: `clip_000042.json`). pose_keypoints_2d of 75 numbers =
// BODY_25, 54 = COCO-18, 78 = HALPE_26 (one layout per folder). person_id is
// ignored: the sequence is untracked.
KeypointSequence ReadOpenPoseFolder(const std::string& dir, const KeypointReadOptions& options);

// The frame number in "clip_000000000042_keypoints.json", or nullopt when the
// name does not have the form *_<12 digits>_keypoints.json (not range-checked).
std::optional<int64_t> OpenPoseFrameNumber(std::string_view name);

// The layout shared by the files of one OpenPose folder: set by the first
// person seen (in `file`); every later person must have it.
struct OpenPoseFolderLayout {
  std::optional<KeypointLayout> layout;
  std::string file;
};
// One OpenPose frame file in memory (path names it in messages), as
// ReadOpenPoseFolder reads each file: {"people": [{"pose_keypoints_2d": [...]}, ...]}.
// With `folder`, the layout is checked against (and recorded in) it; without,
// the people of this file must share one layout. Confidences above 1 are
// clamped to 1 (counted in *clamps when given).
KeypointFrame ParseOpenPoseFrame(const std::string& text, const std::string& path, int frame,
                                 const KeypointReadOptions& options, OpenPoseFolderLayout* folder = nullptr,
                                 ConfidenceClamps* clamps = nullptr);

// One line of a keypoint stream (docs/formats.md "Keypoint streams"): an
// OpenPose frame object, {"people": [...]}, with an optional "frame" (an
// integer, 0 to kMaxFrameNumber; default_frame without it). where names the
// line in messages ("<stdin>: line 7"). The layout is checked against (and
// recorded in) *layout as for a folder.
KeypointFrame ParseKeypointLine(const std::string& line, const std::string& where, int default_frame,
                                const KeypointReadOptions& options, OpenPoseFolderLayout* layout);

// A COCO results file: a JSON array of {image_id, category_id,
// keypoints: [x, y, score] * 17, score, box?, idx?}. image_id is a frame file
// name (frame = its last run of digits, "frame_000035.png" -> 35) or a
// number. idx (an integer, or a list of floats: the first, rounded) is the
// track id; tracked only when every detection has one.
KeypointSequence ReadCocoResults(const std::string& path, const KeypointReadOptions& options);
// The same, from text in memory (path names it in messages).
KeypointSequence ParseCocoResults(const std::string& text, const std::string& path, const KeypointReadOptions& options);

// The long CSV of `plcr lift` (ReadKeypointsCsv); tracked = true, people of a
// frame sorted by track.
KeypointSequence ReadKeypointCsvSequence(const std::string& path, const KeypointReadOptions& options);

// The format kAuto resolves to for path (docs/formats.md "Telling the
// formats apart"): a folder by its files (*_keypoints.json: OpenPose; *.txt:
// YOLO; numbered *.json by the first one's structure: OpenPose, MMPose or
// MediaPipe); a *.csv by its header (plcr's joint/confidence or MediaPipe's
// landmark/visibility columns); a *.json by its structure (an array of
// image_id results: COCO; MMPose instances or frames; MediaPipe landmarks).
// A format other than kAuto is returned as it is. Throws InputError when
// path is missing or says nothing known.
KeypointFormat DetectKeypointFormat(const std::string& path, KeypointFormat format);

// Reads path in format (kAuto: DetectKeypointFormat). A single OpenPose frame
// file (an object with "people") is an error that says to pass its folder.
// With options.layout, a sequence of another layout is an error.
KeypointSequence ReadKeypoints(const std::string& path, KeypointFormat format, const KeypointReadOptions& options);

}  // namespace plcr
