#include "eval/sequence.h"

#include "internal/rounds.h"
#include "reconstruct/methods.h"
#include "skeleton/pose_error.h"
#include "util/error.h"
#include "util/option_names.h"
#include "util/parallel.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <random>

namespace plcr {

void SequenceSums::Add(const SequenceSums& o) {
  frames += o.frames;
  hits += o.hits;
  failures += o.failures;
  error_sum += o.error_sum;
  pa_mpjpe_sum += o.pa_mpjpe_sum;
  accel_error_sum += o.accel_error_sum;
  accel_output_sum += o.accel_output_sum;
  accel_truth_sum += o.accel_truth_sum;
  accel_count += o.accel_count;
  depth_frames += o.depth_frames;
  depth_flipped += o.depth_flipped;
  wrist_frames += o.wrist_frames;
  wrist_flipped += o.wrist_flipped;
  cpu_seconds += o.cpu_seconds;
  pmp_runs += o.pmp_runs;
}

std::vector<SequenceVariant> SequenceVariants() {
  TrackOptions cold, cold_smooth, video, video_body;
  cold.warm_start = cold.smoothing = false;
  cold_smooth.warm_start = false;
  video_body.track_body = true;
  return {{"independent frames", cold},
          {"cold + One Euro", cold_smooth},
          {"video (warm + One Euro)", video},
          {"video + one body", video_body}};
}

SequenceSums SequenceReport::Pooled(const std::string& variant, size_t level) const {
  SequenceSums s;
  for (const SequenceSums& r : sums.at(variant).at(level)) s.Add(r);
  return s;
}

namespace {

const Eigen::Vector2d kImageCentre(320, 240);

// A clip: frames [start, start + frames) of a test trial.
struct Clip {
  const DatasetTrial* trial = nullptr;
  size_t start = 0, frames = 0;
  int index = 0;  // in its round (the camera's and the noise's seed)
};

std::vector<Clip> ClipsOf(const RoundPlan& plan, const EvalOptions& options) {
  std::vector<Clip> clips;
  const size_t length = static_cast<size_t>(options.clip_frames);
  for (const DatasetTrial* t : plan.test) {
    const size_t n = t->clip.joints_in_world.size();
    if (n < 3) continue;
    if (n <= length) {
      clips.push_back({t, 0, n, static_cast<int>(clips.size())});
      continue;
    }
    const size_t count = std::min<size_t>(static_cast<size_t>(options.clips_per_trial), n / length);
    for (size_t c = 0; c < count; ++c) {
      const size_t start = count == 1 ? (n - length) / 2 : c * (n - length) / (count - 1);
      clips.push_back({t, start, length, static_cast<int>(clips.size())});
    }
  }
  return clips;
}

// What every clip of a round shares.
struct SequenceRoundContext {
  const EvalOptions& options;
  const ReconstructionModel& model;
  const ReconstructOptions& reconstruct;
  int round = 0;
  double scale = 1;         // of the protocol camera
  JointPositions fallback;  // the pose scored when a frame fails
};

// One clip's truth: the joints in the view frame and their clean projections.
struct ClipTruth {
  std::vector<JointPositions> joints_in_view;
  std::vector<Observation> clean;
  double frame_time = 1.0 / 30;
};

ClipTruth MakeClipTruth(const SequenceRoundContext& ctx, const Clip& clip) {
  const auto& all = clip.trial->clip.joints_in_world;
  WeakPerspectiveCamera camera = ProtocolCamera(ctx.options.seed, 1000 + ctx.round, clip.index, ctx.scale);
  Eigen::Vector3d mean_waist = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < clip.frames; ++f) mean_waist += all[clip.start + f].col(kWaist);
  mean_waist /= static_cast<double>(clip.frames);
  camera.translation = kImageCentre - camera.Projection() * mean_waist;
  ClipTruth truth;
  truth.frame_time = clip.trial->clip.frame_time > 0 ? clip.trial->clip.frame_time : 1.0 / 30;
  for (size_t f = 0; f < clip.frames; ++f) {
    const JointPositions& joints = all[clip.start + f];
    truth.joints_in_view.push_back(ToViewFrame(joints, camera, kImageCentre));
    Observation o;
    o.keypoints_in_image = camera.Project(joints);
    truth.clean.push_back(o);
  }
  return truth;
}

std::vector<Observation> WithNoise(const SequenceRoundContext& ctx, const Clip& clip, const ClipTruth& truth,
                                   size_t level) {
  const double k = ctx.options.noise[level];
  std::vector<Observation> noisy = truth.clean;
  if (k <= 0) return noisy;
  std::mt19937_64 rng(SplitMix(ctx.options.seed ^ SplitMix((static_cast<uint64_t>(ctx.round) << 40) ^
                                                           (static_cast<uint64_t>(clip.index) << 16) ^ level)));
  for (Observation& o : noisy) {
    const double width = o.keypoints_in_image.row(0).maxCoeff() - o.keypoints_in_image.row(0).minCoeff();
    std::normal_distribution<double> normal(0.0, k * width);
    for (int l = 0; l < kNumJoints; ++l) o.keypoints_in_image.col(l) += Eigen::Vector2d(normal(rng), normal(rng));
  }
  return noisy;
}

// The depth order of the pairs in one frame (view frame: z towards the camera).
void ScoreDepthOrder(const JointPositions& output, const JointPositions& truth, SequenceSums* s) {
  static constexpr int kPairs[4][2] = {{kLWrist, kRWrist}, {kLElbow, kRElbow}, {kLKnee, kRKnee}, {kLAnkle, kRAnkle}};
  bool counted = false, flipped = false;
  for (int p = 0; p < 4; ++p) {
    const double truth_dz = truth(2, kPairs[p][0]) - truth(2, kPairs[p][1]);
    if (std::abs(truth_dz) < kDepthOrderMarginCm) continue;
    const bool wrong = (output(2, kPairs[p][0]) - output(2, kPairs[p][1])) * truth_dz < 0;
    counted = true;
    flipped = flipped || wrong;
    if (p == 0) {
      ++s->wrist_frames;
      s->wrist_flipped += wrong ? 1 : 0;
    }
  }
  s->depth_frames += counted ? 1 : 0;
  s->depth_flipped += flipped ? 1 : 0;
}

// Second differences where a frame and both neighbours were reconstructed.
void ScoreAcceleration(const std::vector<JointPositions>& output, const std::vector<char>& ok,
                       const std::vector<JointPositions>& truth, SequenceSums* s) {
  for (size_t f = 1; f + 1 < output.size(); ++f) {
    if (!ok[f - 1] || !ok[f] || !ok[f + 1]) continue;
    const JointPositions a_out =
        RootRelative(output[f + 1]) - 2 * RootRelative(output[f]) + RootRelative(output[f - 1]);
    const JointPositions a_truth = RootRelative(truth[f + 1]) - 2 * RootRelative(truth[f]) + RootRelative(truth[f - 1]);
    for (int l = 0; l < kNumJoints; ++l) {
      if (l == kWaist) continue;
      s->accel_error_sum += (a_out.col(l) - a_truth.col(l)).norm();
      s->accel_output_sum += a_out.col(l).norm();
      s->accel_truth_sum += a_truth.col(l).norm();
      ++s->accel_count;
    }
  }
}

// One variant on one clip at one noise level.
SequenceSums RunVariant(const SequenceRoundContext& ctx, const SequenceVariant& variant, const ClipTruth& truth,
                        const std::vector<Observation>& observed) {
  SequenceSums s;
  TrackReconstructor track(ctx.model, ctx.reconstruct, variant.track, kImageCentre);
  const size_t n = observed.size();
  std::vector<JointPositions> output(n, ctx.fallback);
  std::vector<char> ok(n, 0);
  for (size_t f = 0; f < n; ++f) {
    const double start = ThreadCpuSeconds();
    const TrackStep frame = track.Step(static_cast<int>(f), static_cast<double>(f) * truth.frame_time, observed[f]);
    s.cpu_seconds += ThreadCpuSeconds() - start;
    s.pmp_runs += frame.result.pmp_runs;
    ok[f] = frame.ok ? 1 : 0;
    if (frame.ok) output[f] = frame.joints_in_view;
    const PoseError e = EvaluatePose(output[f], truth.joints_in_view[f]);
    ++s.frames;
    s.hits += frame.ok && e.max_joint < ctx.options.threshold ? 1 : 0;
    s.failures += frame.ok ? 0 : 1;
    s.error_sum += e.max_joint;
    s.pa_mpjpe_sum += e.pa_mpjpe_17;
    if (frame.ok) ScoreDepthOrder(output[f], truth.joints_in_view[f], &s);
  }
  ScoreAcceleration(output, ok, truth.joints_in_view, &s);
  return s;
}

// Per variant, per level: a clip's sums (or a chunk's).
using ClipSums = std::vector<std::vector<SequenceSums>>;

void RunSequenceRound(const RoundPlan& plan, int r, const EvalOptions& options, const std::string& method, int threads,
                      const EvalProgress& progress, SequenceReport* report) {
  const std::vector<SequenceVariant> variants = SequenceVariants();
  EvalRound round = plan.info;
  round.index = r;
  const std::vector<Clip> clips = ClipsOf(plan, options);
  Timer train_timer;
  const ReconstructionModel model(TrainRoundModel(plan, options, threads, &round.train_poses));
  round.train_seconds = train_timer.Seconds();
  ReconstructOptions reconstruct;
  ReconstructOptionsForMethod(method, &reconstruct);
  const SequenceRoundContext ctx{options,
                                 model,
                                 reconstruct,
                                 r,
                                 options.subject_height_px / StandingHeight(model.model().skeleton),
                                 ToJointPositions(model.model().global_mean)};
  std::mutex merge_mutex;
  Timer test_timer;
  tbb::parallel_for(size_t(0), clips.size(), [&](size_t c) {
    const ClipTruth truth = MakeClipTruth(ctx, clips[c]);
    ClipSums sums(variants.size(), std::vector<SequenceSums>(options.noise.size()));
    for (size_t level = 0; level < options.noise.size(); ++level) {
      const std::vector<Observation> observed = WithNoise(ctx, clips[c], truth, level);
      for (size_t v = 0; v < variants.size(); ++v) sums[v][level] = RunVariant(ctx, variants[v], truth, observed);
    }
    std::lock_guard<std::mutex> lock(merge_mutex);
    for (size_t v = 0; v < variants.size(); ++v)
      for (size_t level = 0; level < options.noise.size(); ++level)
        report->sums[variants[v].name][level][static_cast<size_t>(r)].Add(sums[v][level]);
  });
  for (const Clip& clip : clips) round.test_poses += static_cast<int>(clip.frames);
  report->clips += static_cast<int>(clips.size());
  report->frames += round.test_poses;
  report->rounds.push_back(round);
  if (progress) {
    const SequenceSums& s = report->sums[variants[2].name][0][static_cast<size_t>(r)];
    progress(fmt::format(
        "round {} {}: train {} poses ({:.1f} s), {} clips, {} frames ({:.1f} s); {} at k = {}: "
        "rec_rate {:.1f}%",
        r + 1, round.name, round.train_poses, round.train_seconds, clips.size(), round.test_poses, test_timer.Seconds(),
        variants[2].name, options.noise[0], s.frames ? 100.0 * s.hits / s.frames : 0.0));
  }
}

}  // namespace

SequenceReport RunSequenceEvaluation(const Dataset& train, const Dataset& test, const EvalOptions& options,
                                     const EvalProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("eval", why);
  if (options.protocol != "sequence")
    throw OptionError(OptionName("eval.protocol"),
                      "RunSequenceEvaluation runs the sequence protocol, got '" + options.protocol + "'");
  if (options.noise.empty()) throw OptionError(OptionName("eval.noise"), "needs at least one level (e.g. 0)");
  Timer total_timer;
  SequenceReport report;
  report.options = options;
  report.method = options.methods.empty() ? "default" : options.methods.front();
  report.noise = options.noise;
  std::vector<std::string> categories;
  const std::vector<RoundPlan> plans = PlanRounds(train, test, options, &categories);
  for (const SequenceVariant& v : SequenceVariants()) {
    report.variants.push_back(v.name);
    report.sums[v.name].assign(options.noise.size(), std::vector<SequenceSums>(plans.size()));
  }
  for (const DatasetTrial& t : test.trials)
    if (t.clip.frame_time > 0) {
      report.frame_rate = 1.0 / t.clip.frame_time;
      break;
    }
  const int threads = ResolveThreads(options.threads);
  RunInArena(threads, [&] {
    for (size_t r = 0; r < plans.size(); ++r)
      RunSequenceRound(plans[r], static_cast<int>(r), options, report.method, threads, progress, &report);
  });
  if (report.clips == 0) throw InputError("eval", "the test data has no trial of 3 or more poses to make a clip of");
  report.total_seconds = total_timer.Seconds();
  return report;
}

namespace {

double Share(int part, int whole) { return whole > 0 ? 100.0 * part / whole : 0.0; }

std::string LevelText(double k) { return fmt::format("{}", k); }

}  // namespace

std::string FormatMarkdown(const SequenceReport& report) {
  const EvalOptions& o = report.options;
  std::string s = fmt::format(
      "## The sequence protocol\n\n{} rounds (leave one subject out), {} clips of at most {} frames at "
      "{:.4g} Hz ({} frames per variant and level), one random camera per clip (seed {}), fresh 2D noise per frame "
      "(std k x the frame's bounding-box width); method {}; rec_rate: normalized max joint error < {}. Acceleration: "
      "second differences of the root-relative joints, mm/frame^2; depth flips: frames where the left/right depth "
      "order of the wrists, elbows, knees or ankles (pairs at least {} cm apart in truth) is the wrong way round.\n\n",
      report.rounds.size(), report.clips, o.clip_frames, report.frame_rate, report.frames, o.seed, report.method,
      o.threshold, kDepthOrderMarginCm);
  s += "| variant | k | rec_rate | rec_error | PA-MPJPE mm | accel error | output accel | truth accel | depth flips "
       "| wrist flips | CPU ms/frame | PMP runs/frame |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (size_t level = 0; level < report.noise.size(); ++level)
    for (const std::string& v : report.variants) {
      const SequenceSums p = report.Pooled(v, level);
      const double per = 1.0 / std::max(p.frames, 1);
      const double per_accel = 10.0 / static_cast<double>(std::max<long>(p.accel_count, 1));
      s += fmt::format(
          "| {} | {} | {:.1f}% | {:.3f} | {:.1f} | {:.2f} | {:.2f} | {:.2f} | {:.1f}% | {:.1f}% | {:.2f} | "
          "{:.1f} |\n",
          v, LevelText(report.noise[level]), 100.0 * p.hits * per, p.error_sum * per, 10 * p.pa_mpjpe_sum * per,
          p.accel_error_sum * per_accel, p.accel_output_sum * per_accel, p.accel_truth_sum * per_accel,
          Share(p.depth_flipped, p.depth_frames), Share(p.wrist_flipped, p.wrist_frames), 1e3 * p.cpu_seconds * per,
          static_cast<double>(p.pmp_runs) * per);
    }
  s += "\n### rec_rate per round\n\n| variant | k |";
  for (const EvalRound& r : report.rounds) s += " " + r.name + " |";
  s += " mean of rounds |\n|---|---|";
  for (size_t i = 0; i <= report.rounds.size(); ++i) s += "---|";
  s += "\n";
  for (size_t level = 0; level < report.noise.size(); ++level)
    for (const std::string& v : report.variants) {
      s += fmt::format("| {} | {} |", v, LevelText(report.noise[level]));
      double mean = 0;
      for (const SequenceSums& r : report.sums.at(v)[level]) {
        s += fmt::format(" {:.1f}% |", Share(r.hits, r.frames));
        mean += Share(r.hits, r.frames) / static_cast<double>(report.rounds.size());
      }
      s += fmt::format(" {:.1f}% |\n", mean);
    }
  s += fmt::format("\n{:.1f} s in all.\n", report.total_seconds);
  return s;
}

nlohmann::json ToJson(const SequenceReport& report) {
  nlohmann::json j;
  j["protocol"] = "sequence";
  j["method"] = report.method;
  j["seed"] = report.options.seed;
  j["clip_frames"] = report.options.clip_frames;
  j["clips_per_trial"] = report.options.clips_per_trial;
  j["frame_rate_hz"] = report.frame_rate;
  j["clips"] = report.clips;
  j["frames"] = report.frames;
  j["threshold"] = report.options.threshold;
  j["depth_order_margin_cm"] = kDepthOrderMarginCm;
  j["total_seconds"] = report.total_seconds;
  for (const EvalRound& r : report.rounds)
    j["rounds"].push_back({{"name", r.name},
                           {"subject", r.subject},
                           {"train_poses", r.train_poses},
                           {"test_frames", r.test_poses},
                           {"train_seconds", r.train_seconds}});
  for (const std::string& v : report.variants)
    for (size_t level = 0; level < report.noise.size(); ++level) {
      nlohmann::json row;
      row["variant"] = v;
      row["noise"] = report.noise[level];
      std::vector<nlohmann::json> per_round;
      for (size_t r = 0; r < report.rounds.size(); ++r) {
        const SequenceSums& s = report.sums.at(v)[level][r];
        per_round.push_back({{"round", report.rounds[r].name},
                             {"frames", s.frames},
                             {"hits", s.hits},
                             {"failures", s.failures},
                             {"error_sum", s.error_sum},
                             {"pa_mpjpe_cm_sum", s.pa_mpjpe_sum},
                             {"accel_error_cm_sum", s.accel_error_sum},
                             {"accel_output_cm_sum", s.accel_output_sum},
                             {"accel_truth_cm_sum", s.accel_truth_sum},
                             {"accel_count", s.accel_count},
                             {"depth_frames", s.depth_frames},
                             {"depth_flipped", s.depth_flipped},
                             {"wrist_frames", s.wrist_frames},
                             {"wrist_flipped", s.wrist_flipped},
                             {"cpu_seconds", s.cpu_seconds},
                             {"pmp_runs", s.pmp_runs}});
      }
      const SequenceSums p = report.Pooled(v, level);
      const double per = 1.0 / std::max(p.frames, 1);
      const double per_accel = 10.0 / static_cast<double>(std::max<long>(p.accel_count, 1));
      row["rec_rate"] = p.hits * per;
      row["rec_error"] = p.error_sum * per;
      row["pa_mpjpe_mm"] = 10 * p.pa_mpjpe_sum * per;
      row["accel_error_mm_per_frame2"] = p.accel_error_sum * per_accel;
      row["accel_output_mm_per_frame2"] = p.accel_output_sum * per_accel;
      row["accel_truth_mm_per_frame2"] = p.accel_truth_sum * per_accel;
      row["depth_flip_share"] = Share(p.depth_flipped, p.depth_frames) / 100;
      row["wrist_flip_share"] = Share(p.wrist_flipped, p.wrist_frames) / 100;
      row["cpu_ms_per_frame"] = 1e3 * p.cpu_seconds * per;
      row["rounds"] = per_round;
      j["rows"].push_back(row);
    }
  return j;
}

}  // namespace plcr
