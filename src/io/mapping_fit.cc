#include "io/mapping_fit.h"

#include "io/model_file.h"
#include "reconstruct/reconstruct.h"
#include "util/option_names.h"
#include "util/error.h"
#include "util/timer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace plcr {

bool MappingFitOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (keypoints.empty()) return fail(OptionName("mapping.keypoints") + " is required (one or more)");
  if (rounds < 1 || rounds > 20)
    return fail(fmt::format("{} must be in [1, 20], got {}", OptionName("mapping.rounds"), rounds));
  if (max_detections < 0)
    return fail(fmt::format("{} must be >= 0, got {}", OptionName("mapping.max_detections"), max_detections));
  if (min_observed_joints < 6 || min_observed_joints > kNumJoints)
    return fail(fmt::format("{} must be in [6, {}], got {}", OptionName("mapping.min_observed_joints"), kNumJoints,
                            min_observed_joints));
  ReconstructOptions r;
  std::string why;
  if (!ReconstructOptionsForMethod(method, &r, &why)) return fail(OptionName("mapping.method") + ": " + why);
  if (!fit.Check(&why) || !read.Check(&why)) return fail(why);
  return true;
}

MappingFitSummary FitKeypointMapping(const MappingFitOptions& options, const MappingFitProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("mapping", why);
  Timer timer;
  const std::string model_path = ResolveModelPath(options.model);
  const ReconstructionModel model(ReadModel(model_path));
  ReconstructOptions method;
  ReconstructOptionsForMethod(options.method, &method);

  // The detections used: well observed ones, evenly spread over each input.
  MappingFitSummary summary;
  std::vector<Observation> detections;
  std::vector<double> boxes;
  nlohmann::json sources = nlohmann::json::array();
  for (const std::string& path : options.keypoints) {
    const KeypointSequence sequence = ReadKeypoints(path, KeypointFormat::kAuto, options.read);
    const std::string layout(KeypointLayoutName(sequence.layout));
    if (summary.layout.empty()) summary.layout = layout;
    if (layout != summary.layout)
      throw InputError(path, fmt::format("has {} keypoints, the first input {}: a mapping is of one layout", layout,
                                         summary.layout));
    std::vector<const Detection*> usable;
    for (const KeypointFrame& f : sequence.frames)
      for (const Detection& d : f.people)
        if (d.observation.NumObserved() >= options.min_observed_joints && !d.box.isEmpty() && d.box.sizes().y() > 0)
          usable.push_back(&d);
    const size_t n =
        options.max_detections > 0 ? std::min<size_t>(usable.size(), options.max_detections) : usable.size();
    for (size_t i = 0; i < n; ++i) {
      const Detection* d = usable[i * usable.size() / std::max<size_t>(n, 1)];
      detections.push_back(d->observation);
      boxes.push_back(d->box.sizes().y());
    }
    sources.push_back({{"keypoints", path}, {"detections", n}, {"usable", usable.size()}});
  }
  if (detections.empty())
    throw InputError(options.keypoints.front(),
                     fmt::format("no detection has {} or more observed joints", options.min_observed_joints));
  summary.detections = static_cast<int>(detections.size());

  summary.rounds =
      FitOffsetsByRounds(model, method, detections, boxes, summary.layout, options.rounds, options.fit, progress);
  summary.mapping.offsets = summary.rounds.back().offsets;
  nlohmann::json rounds = nlohmann::json::array();
  for (const MappingFitRound& r : summary.rounds)
    rounds.push_back({{"mean_reprojection_px", std::round(r.mean_reprojection_px * 100) / 100},
                      {"mean_reprojection_per_box", std::round(r.mean_reprojection_per_box * 1e4) / 1e4},
                      {"detections", r.detections}});
  summary.seconds = timer.Seconds();
  summary.mapping.fit = {{"model", ModelId(model.model())},
                         {"model_name", options.model.empty() ? std::string("default") : options.model},
                         {"method", options.method},
                         {"rounds", options.rounds},
                         {"ridge", options.fit.ridge},
                         {"min_observed_joints", options.min_observed_joints},
                         {"sources", sources},
                         {"per_round", rounds}};
  return summary;
}

}  // namespace plcr
