// What a clip's folder says of its last run, and whether it still holds: the
// two files plcr batch reads there, parsed field by field (a wrongly typed or
// missing field is an InputError naming the file and the field, never a JSON
// library exception), and the resume test built on them.
//   summary.json  plcr video's own: status, frames, tracks, outputs, fingerprint
//   batch.json    the batch's record: status, the arguments, and every output
//                 file with its size, mtime and a checksum of its ends, as they
//                 were when the run ended
#pragma once

#include "batch/batch.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace plcr {

// One output file as it was when the clip's run ended.
struct OutputFileState {
  std::string name;  // in the clip's folder
  int64_t size = 0;
  int64_t mtime_ns = 0;
  std::string ends_fnv;  // FNV-1a 64 of the first and last 16 KiB (hex)
  bool operator==(const OutputFileState& other) const = default;
};

// The state of dir/name now; false when it is not a regular file.
bool StatOutputFile(const std::string& dir, const std::string& name, OutputFileState* state);

// The parts of plcr video's summary.json the batch uses.
struct VideoSummaryFile {
  std::string status;  // "complete", "interrupted", "failed"
  std::string error;
  int frames = 0, tracks = 0;
  std::vector<std::string> outputs;                 // file names in the clip's folder
  nlohmann::json inputs = nlohmann::json::array();  // fingerprint.inputs
  std::string options_fingerprint;                  // fingerprint.options
};
VideoSummaryFile ParseVideoSummaryFile(const std::string& text, const std::string& path);

// batch.json.
struct ClipRecord {
  ClipStatus status = ClipStatus::kPending;
  std::string error;
  double seconds = 0;
  int attempts = 0;
  std::string keypoints, video;
  std::vector<std::string> arguments;
  std::string options_fingerprint;
  std::vector<OutputFileState> outputs;  // summary.json's outputs and summary.json itself
  nlohmann::json ToJson(const std::string& name) const;
};
ClipRecord ParseClipRecord(const std::string& text, const std::string& path);

// batch_plan.json: the clip list --merge reads.
std::vector<BatchClip> ParseBatchPlan(const std::string& text, const std::string& path);

// Whether dir holds a complete run of the clip as given now: "" when it does
// (result's frames and tracks filled), else why not, naming the file (no
// summary, not complete, another argument list, an input changed since, an
// output missing or changed since the run ended, a malformed file).
std::string WhyNotComplete(const BatchClip& clip, const std::string& dir, ClipResult* result);

}  // namespace plcr
