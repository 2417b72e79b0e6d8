// plcr eval --protocol sequence: what a video track gains over single frames.
//
// The rounds are leave-one-subject-out's (EvalOptions::protocol "loso"): each
// round trains its model without the test subject. Each test trial gives
// clips_per_trial clips of clip_frames consecutive poses (at the data's pose
// rate; a shorter trial one clip of all its poses), seen through one fixed
// random camera per clip (ProtocolCamera; the clip's mean waist at the image
// centre, so the person moves in the picture as they move in the world), with
// fresh 2D noise in every frame (std k x that frame's bounding-box width). Each
// clip is reconstructed frame by frame in order by every variant: independent
// cold frames, cold frames + One Euro, and plcr video's path (warm start + One
// Euro, reconstruct/track.h TrackReconstructor), with and without one body per
// track. Scored per frame as the other protocols score (rate at the threshold,
// normalized max joint error, PA-MPJPE), and per clip what only a sequence shows:
// the acceleration error, the output's and the motion's own acceleration, and
// how often the left/right depth order of a joint pair is the wrong way round.
#pragma once

#include "eval/protocol.h"
#include "reconstruct/track.h"

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

namespace plcr {

// A joint pair's depth order counts in a frame when the truth's two joints are
// at least this far apart in depth (cm): nearer than that the order is a coin toss.
constexpr double kDepthOrderMarginCm = 10.0;

// Sums over frames of one (variant, noise level, round).
struct SequenceSums {
  int frames = 0, hits = 0, failures = 0;
  double error_sum = 0, pa_mpjpe_sum = 0;  // normalized max joint error; cm
  // Second differences of the root-relative view-frame joints, over the joints
  // of frames whose two neighbours were reconstructed too: |a_out - a_truth|,
  // |a_out|, |a_truth| (cm/frame^2), and how many joint-frames.
  double accel_error_sum = 0, accel_output_sum = 0, accel_truth_sum = 0;
  long accel_count = 0;
  // Depth order (wrists, elbows, knees, ankles): frames with at least one pair
  // that counts, and of them those with a pair the wrong way round; the same
  // for the wrists alone.
  int depth_frames = 0, depth_flipped = 0, wrist_frames = 0, wrist_flipped = 0;
  double cpu_seconds = 0;  // reconstruction and smoothing, the thread's CPU time
  long pmp_runs = 0;
  void Add(const SequenceSums& other);
};

struct SequenceVariant {
  std::string name;
  TrackOptions track;
};

// The compared variants, in the report's order: "independent frames" (cold,
// unsmoothed), "cold + One Euro", "video" (plcr video's defaults: warm start +
// One Euro), "video + one body" (and track_body).
std::vector<SequenceVariant> SequenceVariants();

struct SequenceReport {
  EvalOptions options;
  std::string method;
  std::vector<std::string> variants;
  std::vector<double> noise;  // the levels run (options.noise)
  std::vector<EvalRound> rounds;
  int clips = 0, frames = 0;  // per variant and level
  double frame_rate = 0;      // Hz, of the first test trial (the clips' pose rate)
  // variant -> level index -> round -> sums
  std::map<std::string, std::vector<std::vector<SequenceSums>>> sums;
  double total_seconds = 0;

  SequenceSums Pooled(const std::string& variant, size_t level) const;
};

// Throws OptionError for bad options, InputError when the data gives no rounds or no clips.
SequenceReport RunSequenceEvaluation(const Dataset& train, const Dataset& test, const EvalOptions& options,
                                     const EvalProgress& progress = nullptr);

std::string FormatMarkdown(const SequenceReport& report);
nlohmann::json ToJson(const SequenceReport& report);

}  // namespace plcr
