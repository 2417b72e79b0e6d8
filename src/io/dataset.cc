#include "io/dataset.h"

#include "util/option_names.h"
#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

namespace plcr {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string JoinOrAny(const std::vector<std::string>& names) {
  return names.empty() ? "any" : fmt::format("{}", fmt::join(names, ","));
}

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

DatasetSource DatasetSource::Parse(const std::string& text_with_rate) {
  DatasetSource source;
  std::string text = text_with_rate;
  const size_t at = text.rfind('@');
  if (at != std::string::npos && at > 0 && at + 1 < text.size()) {
    const std::string rate = text.substr(at + 1);
    char* end = nullptr;
    const double hz = std::strtod(rate.c_str(), &end);
    if (end == rate.c_str() + rate.size()) {
      if (!(hz > 0 && hz <= 1000))
        throw OptionError(OptionName("data.sources") + " " + text_with_rate,
                          fmt::format("the set's pose rate after '@' must be in (0, 1000] Hz, got {}", rate));
      source.pose_rate = hz;
      text = text.substr(0, at);
    }
  }
  const size_t colon = text.rfind(':');
  if (colon != std::string::npos && colon + 1 < text.size() && EndsWith(text, ".csv")) {
    source.data_dir = text.substr(0, colon);
    source.manifest = text.substr(colon + 1);
  } else {
    source.data_dir = text;
  }
  return source;
}

std::string DatasetSource::ToString() const {
  const std::string where = manifest.empty() ? data_dir : data_dir + ":" + manifest;
  return pose_rate > 0 ? fmt::format("{}@{}", where, pose_rate) : where;
}

bool DatasetSelection::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (stride < 0) return fail(fmt::format("stride must be >= 0 (0 = by the pose rate), got {}", stride));
  if (stride == 0 && !(pose_rate > 0 && pose_rate <= 1000))
    return fail(fmt::format("pose rate must be in (0, 1000] Hz, got {}", pose_rate));
  for (const std::string& r : roles)
    if (r.empty()) return fail("an empty role in the role list");
  for (const std::string& c : categories)
    if (c.empty()) return fail("an empty category in the category list");
  return true;
}

int DatasetSelection::StrideFor(double frame_time, double source_rate) const {
  if (stride > 0) return stride;
  if (!(frame_time > 0) || !std::isfinite(frame_time)) return 1;
  const double ratio = (1.0 / frame_time) / (source_rate > 0 ? source_rate : pose_rate);
  return std::max(1, static_cast<int>(std::lround(std::min(ratio, 1e6))));
}

bool DatasetSelection::Keeps(const ManifestEntry& entry) const {
  return (roles.empty() || Contains(roles, entry.role)) && (categories.empty() || Contains(categories, entry.category));
}

std::string DatasetSelection::Describe() const {
  return fmt::format("roles {}; categories {}; {}", JoinOrAny(roles), JoinOrAny(categories),
                     stride > 0 ? fmt::format("stride {}", stride) : fmt::format("{} Hz", pose_rate));
}

int RigGroup(const std::string& rig, std::vector<std::string>* rigs_seen) {
  const auto it = std::find(rigs_seen->begin(), rigs_seen->end(), rig);
  if (it != rigs_seen->end()) return static_cast<int>(it - rigs_seen->begin());
  rigs_seen->push_back(rig);
  return static_cast<int>(rigs_seen->size()) - 1;
}

int Dataset::NumPoses() const {
  int n = 0;
  for (const DatasetTrial& t : trials) n += static_cast<int>(t.clip.joints_in_world.size());
  return n;
}

Dataset LoadDatasets(const std::vector<DatasetSource>& sources, const DatasetSelection& selection,
                     const std::function<void(const std::string&)>& progress) {
  namespace fs = std::filesystem;
  std::string why;
  if (!selection.Check(&why)) throw OptionError("dataset selection", why);
  if (sources.empty()) throw OptionError(OptionName("data.sources"), "no dataset given");
  Dataset dataset;
  dataset.sources = sources;
  for (size_t s = 0; s < sources.size(); ++s) {
    const DatasetSource& source = sources[s];
    if (!fs::is_directory(source.data_dir))
      throw InputError(source.data_dir, "no such directory (expected a folder of BVH files, or one with bvh/)");
    const std::string manifest_path = FindManifest(source.data_dir, source.manifest);
    const std::vector<ManifestEntry> manifest = ReadManifest(manifest_path);
    int kept_here = 0;
    for (const ManifestEntry& entry : manifest) {
      if (!selection.Keeps(entry)) continue;
      fs::path path = fs::path(source.data_dir) / (entry.trial + ".bvh");
      if (!fs::exists(path)) path = fs::path(source.data_dir) / "bvh" / (entry.trial + ".bvh");
      if (!fs::exists(path))
        throw InputError(fmt::format("{}:{}", manifest_path, entry.line),
                         fmt::format("trial {} (manifest line {}) has no file {}.bvh in {} or its bvh/", entry.trial,
                                     entry.line, entry.trial, source.data_dir));
      MotionClip clip = LoadMotionClip(path.string());
      const int stride = selection.StrideFor(clip.frame_time, source.pose_rate);
      std::vector<JointPositions> kept;
      kept.reserve(clip.joints_in_world.size() / static_cast<size_t>(stride) + 1);
      for (size_t f = 0; f < clip.joints_in_world.size(); f += static_cast<size_t>(stride))
        kept.push_back(clip.joints_in_world[f]);
      clip.joints_in_world = std::move(kept);
      clip.frame_time *= stride;
      if (progress)
        progress(fmt::format("read {} ({}, {}, {}): {} poses", entry.trial, entry.category, clip.rig,
                             stride == 1 ? "every frame" : fmt::format("every {}th frame", stride),
                             clip.joints_in_world.size()));
      dataset.trials.push_back({entry, std::move(clip), static_cast<int>(s), stride});
      ++kept_here;
    }
    if (kept_here == 0)
      throw OptionError(OptionName("data.sources") + " " + source.ToString(),
                        fmt::format("{} lists no trials with {} (its roles and categories: see the manifest)",
                                    manifest_path, selection.Describe()));
  }
  return dataset;
}

}  // namespace plcr
