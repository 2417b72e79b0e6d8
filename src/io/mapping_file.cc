#include "io/mapping_file.h"

#include "io/model_file.h"
#include "util/option_names.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

namespace plcr {
namespace {

using Json = nlohmann::json;
constexpr const char* kFormat = "plcr keypoint mapping";
constexpr const char* kUnits = "cm, model frame: +y up, +x from the right hip to the left, facing +z";

}  // namespace

KeypointMappingFile ParseKeypointMapping(const std::string& text, const std::string& path) {
  Json root;
  try {
    root = Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw InputError(fmt::format("{}: byte {}", path, e.byte), "invalid JSON");
  } catch (const Json::out_of_range&) {
    // A number that overflows a double (1e400): json::parse has no position for it.
    throw InputError(path, "invalid JSON: a number out of range (beyond a double's)");
  }
  if (!root.is_object()) throw InputError(path, "expected a JSON object (a plcr keypoint mapping)");
  if (!root.contains("format") || root["format"] != kFormat)
    throw InputError(path, fmt::format("format: expected \"{}\"", kFormat));
  // Compared as a JSON number: 4294967297 is not 1 (get<int> would wrap it).
  if (!root.contains("version") || !root["version"].is_number_integer() || root["version"] != 1)
    throw InputError(path, "version: expected 1");
  if (!root.contains("layout") || !root["layout"].is_string()) throw InputError(path, "layout: expected a string");
  KeypointMappingFile out;
  out.offsets.layout = root["layout"].get<std::string>();
  if (!root.contains("offsets") || !root["offsets"].is_object()) throw InputError(path, "offsets: expected an object");
  for (const auto& [name, value] : root["offsets"].items()) {
    const std::optional<int> joint = JointFromName(name);
    if (!joint) throw InputError(path, fmt::format("offsets.{}: not a joint name", name));
    if (!HasKeypointOffset(*joint))
      throw InputError(path,
                       fmt::format("offsets.{}: this joint has no offset (only the torso and head joints do)", name));
    if (!value.is_array() || value.size() != 3)
      throw InputError(path, fmt::format("offsets.{}: expected [x, y, z]", name));
    for (int k = 0; k < 3; ++k) {
      if (!value[k].is_number() || !std::isfinite(value[k].get<double>()) || std::abs(value[k].get<double>()) > 100)
        throw InputError(path, fmt::format("offsets.{}[{}]: expected a number of cm in [-100, 100]", name, k));
      out.offsets.offset_in_model[*joint][k] = value[k].get<double>();
    }
  }
  if (root.contains("fit")) out.fit = root["fit"];
  return out;
}

KeypointMappingFile ReadKeypointMapping(const std::string& path) {
  return ParseKeypointMapping(ReadFileToString(path, 1 << 20), path);
}

std::string SerializeKeypointMapping(const KeypointMappingFile& mapping) {
  Json offsets = Json::object();
  for (int l = 0; l < kNumJoints; ++l) {
    if (!HasKeypointOffset(l)) continue;
    const Eigen::Vector3d& o = mapping.offsets.offset_in_model[l];
    // Two decimals (0.1 mm): the file stays readable and round trips at that precision.
    auto round = [](double v) { return std::round(v * 100) / 100; };
    offsets[std::string(JointName(l))] = {round(o.x()), round(o.y()), round(o.z())};
  }
  Json root = {{"format", kFormat}, {"version", 1},       {"layout", mapping.offsets.layout},
               {"units", kUnits},   {"offsets", offsets}, {"fit", mapping.fit}};
  return root.dump(2) + "\n";
}

void WriteKeypointMapping(const std::string& path, const KeypointMappingFile& mapping) {
  WriteFileAtomically(path, SerializeKeypointMapping(mapping));
}

std::string BorrowedMappingLayout(const std::string& layout) {
  // Their torso and head joints are made as COCO-17's (io/keypoint_layouts.cc): the
  // midpoints of the shoulders, hips, ears and eyes. No real clip to learn
  // their own from yet (docs/formats.md).
  if (layout == "halpe26" || layout == "wholebody133" || layout == "mediapipe33") return "coco17";
  return "";
}

std::string BundledMappingPath(const std::string& layout) {
  auto bundled = [](const std::string& name) {
    const std::filesystem::path p = std::filesystem::path(BundledModelDir()) / ("mapping-" + name + ".json");
    std::error_code ec;
    return std::filesystem::is_regular_file(p, ec) ? p.string() : std::string();
  };
  std::string path = bundled(layout);
  const std::string borrowed = BorrowedMappingLayout(layout);
  if (path.empty() && !borrowed.empty()) path = bundled(borrowed);
  return path;
}

std::optional<KeypointOffsets> ResolveKeypointMapping(const std::string& value, const std::string& layout,
                                                      std::string* path) {
  if (path) path->clear();
  if (value == "none") return std::nullopt;
  std::string file = value;
  if (value == "auto" || value.empty()) {
    file = BundledMappingPath(layout);
    if (file.empty()) return std::nullopt;
  }
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw OptionError(OptionName("keypoint_mapping"),
                      fmt::format("'{}' is not auto, none or an existing mapping file", value));
  KeypointMappingFile m = ReadKeypointMapping(file);
  if (!m.offsets.layout.empty() && m.offsets.layout != layout && m.offsets.layout != BorrowedMappingLayout(layout))
    throw OptionError(
        OptionName("keypoint_mapping"),
        fmt::format("{} is a mapping of {} keypoints, the keypoints are {}", file, m.offsets.layout, layout));
  if (path) *path = file;
  return m.offsets;
}

}  // namespace plcr
