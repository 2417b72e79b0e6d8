#include "io/keypoints_csv.h"

#include "util/csv.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bitset>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

namespace plcr {

std::vector<TrackFrame> ParseKeypointsCsv(const std::string& text, const std::string& path, ConfidenceClamps* clamps) {
  static constexpr std::array<const char*, 6> kColumns = {"frame", "track", "joint", "x", "y", "confidence"};
  std::array<int, 6> column{};
  column.fill(-1);
  std::map<std::pair<int, int>, TrackFrame> frames;  // (track, frame)
  std::map<std::pair<int, int>, std::bitset<kNumJoints>> seen;
  bool header = false;
  size_t num_fields = 0;
  CsvReader reader(text, path);  // blank lines skipped, fields trimmed, a BOM skipped
  CsvRecord record;
  while (reader.Next(&record)) {
    const std::vector<std::string>& fields = record.fields;
    const std::string where = FileLine(path, record.line);
    if (!header) {
      for (size_t f = 0; f < fields.size(); ++f)
        for (size_t c = 0; c < kColumns.size(); ++c)
          if (fields[f] == kColumns[c]) column[c] = static_cast<int>(f);
      for (size_t c = 0; c < kColumns.size(); ++c)
        if (column[c] < 0)
          throw InputError(
              where, fmt::format("header has no '{}' column (expected frame,track,joint,x,y,confidence)", kColumns[c]));
      num_fields = fields.size();
      header = true;
      continue;
    }
    if (fields.size() != num_fields)
      throw InputError(where, fmt::format("{} fields, expected {} as in the header", fields.size(), num_fields));
    auto integer = [&](int c) {
      int64_t v = 0;
      const std::string_view f = fields[column[c]];
      const auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (ec != std::errc() || p != f.data() + f.size() || f.empty())
        throw InputError(where, fmt::format("column '{}': expected an integer, got '{}'", kColumns[c], f));
      return v;
    };
    auto number = [&](int c) {
      double v = 0;
      const std::string_view f = fields[column[c]];
      const auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (ec != std::errc() || p != f.data() + f.size() || f.empty())
        throw InputError(where, fmt::format("column '{}': expected a number, got '{}'", kColumns[c], f));
      if (!std::isfinite(v)) throw InputError(where, fmt::format("column '{}': {} is not finite", kColumns[c], f));
      if (std::abs(v) > kMaxAbsKeypointValue)
        throw InputError(where, fmt::format("column '{}': {} is out of range (|value| > 1e7)", kColumns[c], f));
      return v;
    };
    const int64_t frame64 = integer(0), track64 = integer(1);
    if (frame64 < 0 || frame64 > kMaxFrameNumber)
      throw InputError(where, fmt::format("column 'frame': {} is {} (frame numbers are 0 to {})", frame64,
                                          frame64 < 0 ? "negative" : "out of range", kMaxFrameNumber));
    if (track64 < INT_MIN || track64 > INT_MAX)
      throw InputError(where, fmt::format("column 'track': {} is out of range", track64));
    const int frame = static_cast<int>(frame64), track = static_cast<int>(track64);
    const std::string_view joint_name = fields[column[2]];
    const std::optional<int> joint = JointFromName(joint_name);
    if (!joint)
      throw InputError(where, fmt::format("column 'joint': unknown joint '{}' (expected one of waist, spine, "
                                          "chest, neck, head, head_top, r_shoulder, ... l_ankle)",
                                          joint_name));
    const double x = number(3), y = number(4), confidence = number(5);
    if (confidence < 0) throw InputError(where, fmt::format("column 'confidence': {} is negative", confidence));
    if (confidence > 1 && clamps && clamps->count++ == 0)
      clamps->first = fmt::format("{}: column 'confidence': {}", where, fields[column[5]]);
    auto [it, inserted] = frames.try_emplace({track, frame});
    TrackFrame& tf = it->second;
    if (inserted) {
      tf.frame = frame;
      tf.track = track;
      tf.observation.weights.setZero();
    }
    std::bitset<kNumJoints>& have = seen[{track, frame}];
    if (have[*joint])
      throw InputError(where, fmt::format("joint {} of frame {} track {} appears twice", joint_name, frame, track));
    have[*joint] = true;
    tf.observation.keypoints_in_image.col(*joint) << x, y;
    tf.observation.weights[*joint] = std::min(confidence, 1.0);
  }
  if (!header) throw InputError(path, "empty file: expected the header frame,track,joint,x,y,confidence");
  std::vector<TrackFrame> out;
  out.reserve(frames.size());
  for (auto& [key, tf] : frames) out.push_back(std::move(tf));
  return out;
}

std::vector<TrackFrame> ReadKeypointsCsv(const std::string& path, ConfidenceClamps* clamps) {
  return ParseKeypointsCsv(ReadFileToString(path, kMaxKeypointFileBytes), path, clamps);
}

}  // namespace plcr
