// plcr mapping: learn a detector layout's keypoint offsets from its output on real video.
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/keypoint_options.h"
#include "cli/progress.h"
#include "io/mapping_fit.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <cstdio>
#include <memory>

namespace plcr {
namespace {

struct MappingArgs {
  MappingFitOptions options;
  KeypointReadArgs keypoint_read;  // --keypoint-layout, --image-size
  std::string out;
  bool quiet = false;
};

int RunMapping(MappingArgs args) {
  ResolveKeypointReadArgs(args.keypoint_read, &args.options.read);
  std::string why;
  if (!args.options.Check(&why)) throw OptionError("mapping", why);
  CheckOutputFile(args.out);
  ProgressLine line("mapping", "detections", args.quiet);
  const MappingFitSummary s = FitKeypointMapping(args.options, [&](int round, int done, int total) {
    line.Update(static_cast<int64_t>(round) * total + done, static_cast<int64_t>(args.options.rounds + 1) * total);
  });
  line.Finish();
  WriteKeypointMapping(args.out, s.mapping);
  if (!args.quiet) {
    for (size_t r = 0; r < s.rounds.size(); ++r)
      std::fprintf(stderr, "mapping: %s %zu: %d detections, reprojection %.2f px (%.2f%% of the box)\n",
                   r == 0 ? "without offsets," : "round", r, s.rounds[r].detections, s.rounds[r].mean_reprojection_px,
                   100 * s.rounds[r].mean_reprojection_per_box);
    for (int l = 0; l < kNumJoints; ++l) {
      if (!HasKeypointOffset(l)) continue;
      const Eigen::Vector3d& o = s.mapping.offsets.offset_in_model[l];
      std::fprintf(stderr, "mapping: %-10s offset %6.2f %6.2f %6.2f cm\n", std::string(JointName(l)).c_str(), o.x(),
                   o.y(), o.z());
    }
    std::fprintf(stderr, "mapping: %s layout, %d detections, %.1f s\n", s.layout.c_str(), s.detections, s.seconds);
  }
  std::printf("wrote %s\n", args.out.c_str());
  return kExitOk;
}

}  // namespace

CommandRunner AddMappingCommand(CLI::App& app) {
  auto args = std::make_shared<MappingArgs>();
  MappingFitOptions& o = args->options;
  app.add_option("--keypoints,-k", o.keypoints,
                 "a detector's output on real video (OpenPose folder, COCO results JSON); repeatable, one layout")
      ->required();
  app.add_option("--out,-o", args->out,
                 "the mapping file to write (JSON; the bundled ones: models/mapping-<layout>.json)")
      ->required();
  AddModelOption(app, &o.model);
  app.add_option("--method", o.method, "reconstruction method (see plcr lift --help)")->capture_default_str();
  app.add_option("--rounds", o.rounds, "fits, each after reconstructing every detection with the offsets so far")
      ->capture_default_str();
  app.add_option("--max-detections", o.max_detections, "detections used per input, spread over its frames (0 = all)")
      ->capture_default_str();
  app.add_option("--min-joints", o.min_observed_joints, "detections with fewer observed joints are not used")
      ->capture_default_str();
  app.add_option("--ridge", o.fit.ridge, "ridge pulling the offsets to 0 (relative)")->capture_default_str();
  app.add_option("--min-confidence", o.read.min_confidence, "keypoints below this confidence count as missing")
      ->capture_default_str();
  AddKeypointReadOptions(app, args->keypoint_read, "none: such keypoints need it");
  AddYesNoOption(app, "--quiet,-q", &args->quiet, "no progress or figures on stderr");
  return [args] { return RunMapping(*args); };
}

}  // namespace plcr
