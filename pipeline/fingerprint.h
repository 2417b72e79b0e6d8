// What a `plcr video` run was made from, recorded in its summary.json so that
// `plcr batch` can tell a finished clip from one whose inputs or options changed:
//   "fingerprint": {"inputs": [{"role", "path", "size", "mtime_ns"[, "files"]}...],
//                   "options": "<16 hex digits>", "options_text": "..."}
// An input folder (OpenPose JSON) counts its regular files: size summed, mtime
// the newest, "files" their number. The options are every VideoOptions field
// that changes an output (not --out, --threads, --max-frames-in-flight): the
// fields of the table of video_options.h (VisitVideoOptionFields) it marks so.
#pragma once

#include "pipeline/video_pipeline.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace plcr {

// {"role", "path", "size", "mtime_ns"} of a file or folder; "missing": true
// when it cannot be read (then never equal to a real one).
nlohmann::json InputFingerprint(const std::string& role, const std::string& path);

// The canonical text of the output-changing options, and its FNV-1a 64 hash.
std::string VideoOptionsText(const VideoOptions& options);
std::string Fnv1a64Hex(const std::string& text);

// The "inputs" array: the keypoints, the video (if any) and the model file, as
// they are on disk now. plcr video takes it before it reads them, so that an
// input that changes during the run (a keypoint folder still growing) is
// recorded as it was read, and a later resume sees the change.
nlohmann::json VideoInputFingerprints(const VideoOptions& options, const std::string& model_path);

// The whole "fingerprint" object: inputs (VideoInputFingerprints) and options.
nlohmann::json VideoFingerprint(const VideoOptions& options, const nlohmann::json& inputs);

}  // namespace plcr
