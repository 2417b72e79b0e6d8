// What a `plcr video` run was made from, recorded in its summary.json so that
// `plcr batch` can tell a finished clip from one whose inputs or options changed:
//   "fingerprint": {"inputs": [{"role", "path", "size", "mtime_ns"[, "files"]}...],
//                   "options": "<16 hex digits>", "options_text": "..."}
// An input folder (OpenPose JSON) counts its regular files: size summed, mtime
// the newest, "files" their number. The options are every VideoOptions field
// that changes an output (not --out, --threads, --max-frames-in-flight).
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

// The whole "fingerprint" object (model_path: the resolved model file).
nlohmann::json VideoFingerprint(const VideoOptions& options, const std::string& model_path);

}  // namespace plcr
