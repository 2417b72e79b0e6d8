// What the keypoint readers (keypoints.cc, keypoints_mmpose.cc,
// keypoints_normalized.cc) share: the positioned JSON parser, checked
// numbers, the numbered files of a folder, the assembly of a sequence. Not
// part of the io API: included by those files only.
#pragma once

#include "io/keypoints.h"
#include "util/error.h"
#include "util/limits.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plcr::keypoints_internal {

using Json = nlohmann::json;

// The JSON text (path names it in messages); a parse error is an InputError
// with its byte offset.
Json ParseJson(const std::string& text, const std::string& path);

// A short description of a JSON value for error messages: its type and text.
std::string Describe(const Json& v);

// The number at v, checked: a JSON number, finite, |v| <= 1e7
// (kMaxAbsKeypointValue: beyond, not a pixel coordinate or a confidence but a
// broken file). field() names it (built only when there is an error).
template <typename FieldFn>
double CheckedNumber(const Json& v, const std::string& path, const FieldFn& field) {
  if (!v.is_number()) throw InputError(path, fmt::format("{}: expected a number, got {}", field(), Describe(v)));
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(path, fmt::format("{}: {} is not a finite number", field(), v.dump()));
  if (std::abs(d) > kMaxAbsKeypointValue)
    throw InputError(path, fmt::format("{}: {} is out of range (|value| > 1e7)", field(), v.dump()));
  return d;
}

// A confidence c read at `where` (a field name for messages): negative is an
// error; above 1 is clamped to 1 and counted in *clamps (`shown` is the value
// as the file has it).
double CheckedConfidence(double c, const std::string& path, const std::string& where, const std::string& shown,
                         ConfidenceClamps* clamps);

// Reads an array of x, y, c triples into xyc (size 3 * count); checks every
// number and that confidences are not negative; clamps those above 1 to 1,
// counted in *clamps.
template <typename FieldFn>
void ReadTriples(const Json& array, int count, const std::string& path, const FieldFn& field, double* xyc,
                 ConfidenceClamps* clamps) {
  for (int i = 0; i < 3 * count; ++i) {
    xyc[i] = CheckedNumber(array[i], path, [&] { return fmt::format("{}[{}]", field(), i); });
    if (i % 3 == 2)
      xyc[i] = CheckedConfidence(xyc[i], path, fmt::format("{}[{}]", field(), i), array[i].dump(), clamps);
  }
}

// The detection of a detector's keypoint array (MapKeypoints and its box).
Detection MakeDetection(KeypointLayout layout, const double* xyc, int count, double min_confidence);

// Throws OptionError when the options do not pass Check.
void CheckOptions(const KeypointReadOptions& options);

// The number of the last run of digits in s ("frame_000035.png" -> 35),
// nullopt when s has none; a number above kMaxFrameNumber comes back as
// kMaxFrameNumber + 1 (not parsed further).
std::optional<int64_t> LastNumberOf(std::string_view s);

// The regular files of dir whose name ends with ext (lower case, ".json")
// and has a number (LastNumberOf of the name without ext), by that number
// plus frame_offset. Throws InputError naming the file for a frame out of
// range (0 to kMaxFrameNumber; offset_note, when given, says why the offset)
// or one that appears twice.
std::map<int, std::string> NumberedFiles(const std::string& dir, std::string_view ext, int frame_offset,
                                         std::string_view offset_note = "");

// The sequence of frames (frame -> its people), its extent, format, layout;
// tracked when given. Then, with options.layout, an InputError naming path
// when the layout is another.
KeypointSequence MakeSequence(const std::string& path, KeypointFormat format, KeypointLayout layout, bool tracked,
                              std::map<int, std::vector<Detection>> frames, const ConfidenceClamps& clamps,
                              const KeypointReadOptions& options);

// Throws InputError naming path when options.layout is given and is not layout.
void CheckLayoutOption(const std::string& path, KeypointLayout layout, const KeypointReadOptions& options);

// The extension of path, lower case (".json"), "" without one.
std::string LowerExtension(const std::string& path);

// The image size of normalized coordinates, checked: an InputError naming
// path and the format when options give none.
void RequireImageSize(const std::string& path, KeypointFormat format, const KeypointReadOptions& options);

// --format auto (keypoint_format_detection.cc): the format of path; a single
// .json file's text, read to tell, is left in *text for the reader.
KeypointFormat DetectFormat(const std::string& path, std::string* text);
// The frame number in a single file's name (the last number of its stem), 0 without one or above the limit.
int FrameOfSingleFile(const std::string& path);

}  // namespace plcr::keypoints_internal
