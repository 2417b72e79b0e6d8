#include "pipeline/video_pipeline.h"

#include "io/mapping_file.h"
#include "reconstruct/body.h"

#include "io/bvh_writer.h"
#include "io/model_file.h"
#include "pipeline/fingerprint.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"
#include "util/stats.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/flow_graph.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>
#include <tuple>
#include <unistd.h>
#include <utility>

namespace plcr {

namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct TrackResult {
  int track = 0;
  bool ok = false;
  std::string status;
  JointPositions joints_in_view = JointPositions::Constant(kNaN);
  double scale = 0;
  double reprojection_error = kNaN;
  int anchor = -1;
  Observation observed;
  // What the reconstruction fitted (the observation moved by the keypoint
  // mapping), the bone scales that best explain it with this frame's pose.
  Observation fitted;
  BodyScales body = UnitBodyScales();
  double seconds = 0;
};

struct FrameJob {
  int ordinal = 0;  // 0, 1, 2, ... in processing order (the sequencer's key)
  int frame = 0;    // frame index of the video / keypoints
  // Presentation time, seconds: the video frame's timestamp from the first
  // frame's (variable frame rates kept), or frame / fps without a video.
  double time_s = 0;
  Image image;
  std::vector<Detection> people;
  std::vector<TrackResult> results;
  Image rendered;
};
using JobPtr = std::shared_ptr<FrameJob>;

// Per track: the warm start (reconstruction, in frame order when used) and
// the smoothing (always in frame order); the two stages never share a field.
struct TrackState {
  bool have_warm = false;
  WarmStart warm;
  int last_reconstructed_frame = -1000;
  std::array<OneEuroFilter, kPoseDim> filters;
  double last_smoothed_time = -1e9;
  // The track's body: the running geometric mean of its frames' bone scales.
  std::array<double, kNumBodyGroups> log_body_sum{};
  int body_frames = 0;
};

std::string CsvNumber(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", v) : "nan"; }

std::atomic<bool> g_stop_requested{false};

// The largest of v that is at most q_hi + kCanvasFence * (q_hi - q_lo)
// (util/limits.h): the extent of v without the values far beyond all the others.
double RobustMax(std::vector<double> v) {
  const double low = Quantile(v, kCanvasQuantileLow), high = Quantile(v, kCanvasQuantileHigh);
  const double fence = high + kCanvasFence * (high - low);
  double max = -std::numeric_limits<double>::infinity();
  for (double x : v)
    if (x <= fence) max = std::max(max, x);
  return max;
}

// The blank canvas without a video: the robust extent of the observed
// keypoints plus 40 px, at least 64x64 and at most kMaxCanvasWidth x
// kMaxCanvasHeight; 640x480 when nothing is observed.
std::pair<int, int> CanvasSize(const KeypointSequence& sequence) {
  std::vector<double> xs, ys;
  for (const KeypointFrame& f : sequence.frames)
    for (const Detection& d : f.people)
      for (int j = 0; j < kNumJoints; ++j)
        if (d.observation.weights[j] > 0) {
          xs.push_back(d.observation.keypoints_in_image(0, j));
          ys.push_back(d.observation.keypoints_in_image(1, j));
        }
  if (xs.empty()) return {640, 480};
  auto side = [](std::vector<double> v, int max_side) {
    return std::min(max_side, static_cast<int>(std::ceil(std::max(64.0, RobustMax(std::move(v)) + 40))));
  };
  return {side(std::move(xs), kMaxCanvasWidth), side(std::move(ys), kMaxCanvasHeight)};
}

// What plcr video writes into --out: overlay.mp4, trajectories.csv,
// summary.json and track_<id>.bvh.
bool IsVideoOutputName(const std::string& name) {
  if (name == "overlay.mp4" || name == "trajectories.csv" || name == "summary.json") return true;
  const std::string prefix = "track_", suffix = ".bvh";
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return false;
  const std::string id = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  const size_t digits = id[0] == '-' ? 1 : 0;
  return id.size() > digits && id.find_first_not_of("0123456789", digits) == std::string::npos;
}

// An output, or the temporary file of one (output.part, .part-<pid>, .tmp-<pid>).
bool IsVideoOutputOrTemporary(const std::string& name) {
  if (IsVideoOutputName(name)) return true;
  for (const std::string ending : {".mp4", ".csv", ".json", ".bvh"}) {
    const size_t at = name.find(ending + ".");
    if (at != std::string::npos) {
      const std::string output = name.substr(0, at + ending.size());
      if (IsVideoOutputName(output) && IsTemporaryOf(name, output)) return true;
    }
  }
  return false;
}

// Refuses an input that is (or, through "." or a symbolic link, resolves to)
// one of the outputs in --out: it would be overwritten or removed.
void CheckInputsAreNotOutputs(const VideoOptions& options) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(options.out_dir), ec);
  if (ec) return;
  for (const auto& [option, path] : {std::pair<std::string, std::string>{"--keypoints", options.keypoints},
                                     {"--video", options.video}}) {
    if (path.empty()) continue;
    const fs::path input = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec || input.parent_path() != out || !IsVideoOutputOrTemporary(input.filename().string())) continue;
    throw OptionError(option, fmt::format("{} is {}, an output plcr video writes into --out {}: it would be "
                                          "overwritten; write into another folder or move the input",
                                          path, input.string(), options.out_dir));
  }
}

// The outputs of an earlier run in the folder (and the temporaries of a run
// that was killed): removed, so that the folder holds this run's outputs
// only. Nothing else is touched.
void RemoveEarlierOutputs(const fs::path& out) {
  std::error_code ec;
  std::vector<fs::path> earlier;
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::file_status status = it->symlink_status(ec);
    if (ec || fs::is_directory(status)) continue;
    if (IsVideoOutputOrTemporary(it->path().filename().string())) earlier.push_back(it->path());
  }
  if (ec) throw OutputError(out.string(), "cannot list the output folder: " + ec.message());
  for (const fs::path& p : earlier)
    if (!fs::remove(p, ec) && ec)
      throw OutputError(p.string(), "cannot remove this output of an earlier run: " + ec.message());
}

// The first error (it stopped the run) with the others appended, as the same
// kind of error (so the exit code is the first's).
[[noreturn]] void ThrowFailures(const std::vector<std::exception_ptr>& errors, const std::vector<std::string>& messages) {
  PLCR_CHECK(!errors.empty());
  if (errors.size() == 1) std::rethrow_exception(errors[0]);
  std::string also;
  for (size_t i = 1; i < messages.size(); ++i) also += "; also " + messages[i];
  auto rest = [](const InputError& e) {
    const std::string what = e.what();
    return e.where().empty() ? what : what.substr(std::min(what.size(), e.where().size() + 2));
  };
  try {
    std::rethrow_exception(errors[0]);
  } catch (const OutputError& e) {
    throw OutputError(e.where(), rest(e) + also);
  } catch (const OptionError& e) {
    throw OptionError(e.where(), rest(e) + also);
  } catch (const InputError& e) {
    throw InputError(e.where(), rest(e) + also);
  }
}

}  // namespace

void RequestVideoStop() { g_stop_requested.store(true); }
bool VideoStopRequested() { return g_stop_requested.load(); }

JointPositions ToViewFrame(const JointPositions& joints_in_model, const WeakPerspectiveCamera& camera,
                           const Eigen::Vector2d& image_centre) {
  JointPositions view;
  const Eigen::Matrix3d& r = camera.rotation;
  const Eigen::Vector2d offset = (camera.translation - image_centre) / camera.scale;
  for (int l = 0; l < kNumJoints; ++l) {
    const Eigen::Vector3d c = r * joints_in_model.col(l);
    view.col(l) = Eigen::Vector3d(c.x() + offset.x(), -c.y() - offset.y(), -c.z());
  }
  return view;
}

// joints with every bone at the model's mean length times its body group's scale (directions kept).
JointPositions WithBoneLengths(const JointPositions& joints, const std::array<double, kNumBones>& mean_length,
                               const BodyScales& body) {
  const std::array<double, kNumBones> group_scale = BoneScales(body);
  std::array<double, kNumBones> scale;
  for (int b = 0; b < kNumBones; ++b) {
    const double length = (joints.col(b + 1) - joints.col(JointParent(b + 1))).norm();
    scale[b] = length > 1e-9 ? mean_length[b] * group_scale[b] / length : 1.0;
  }
  return ScaleBones(joints, scale);
}

// Where view-frame joint l falls in the image: centre + s (x, -y).
Eigen::Vector2d ViewToImage(const JointPositions& joints_in_view, int l, double scale, const Eigen::Vector2d& centre) {
  return {centre.x() + scale * joints_in_view(0, l), centre.y() - scale * joints_in_view(1, l)};
}

// RMS pixel error of view-frame joints against an observation.
double ViewReprojectionError(const JointPositions& joints_in_view, double scale, const Eigen::Vector2d& centre,
                             const Observation& observation) {
  double sum = 0, weight = 0;
  for (int l = 0; l < kNumJoints; ++l) {
    const double w = observation.weights[l];
    if (!(w > 0)) continue;
    sum += w * (ViewToImage(joints_in_view, l, scale, centre) - observation.keypoints_in_image.col(l)).squaredNorm();
    weight += w;
  }
  return weight > 0 ? std::sqrt(sum / weight) : kNaN;
}

bool VideoOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (keypoints.empty()) return fail("--keypoints is required");
  if (out_dir.empty()) return fail("--out is required");
  // A BVH frame lasts at most an hour (BvhWriteOptions), the video encoder takes up to 1000 fps.
  if (!(fps == 0 || (fps >= 1.0 / 3600 && fps <= 1000)))
    return fail(fmt::format("--fps must be 0 (the video's rate, or 25) or in [1/3600, 1000], got {}", fps));
  if (max_frames_in_flight < 1) return fail("--max-frames-in-flight must be >= 1");
  if (threads < 0) return fail("--threads must be >= 0");
  ReconstructOptions r;
  std::string why;
  if (!ReconstructOptionsForMethod(method, &r, &why)) return fail("--method: " + why);
  if (!read.Check(&why) || !tracking.Check(&why) || !encoder.Check(&why) || !overlay.Check(&why)) return fail(why);
  if (!(one_euro.min_cutoff > 0) || !(one_euro.beta >= 0)) return fail("One Euro parameters must be positive");
  return true;
}

VideoSummary RunVideoPipeline(const VideoOptions& options, const VideoProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("video", why);
  Timer total_timer;
  VideoSummary summary;
  // Before any work: no input is an output, and no other run writes into the
  // folder (a folder that does not exist yet is locked once it is made).
  CheckInputsAreNotOutputs(options);
  CheckOutputFolder(options.out_dir);
  std::unique_ptr<FolderLock> lock;
  std::error_code ec;
  if (fs::is_directory(options.out_dir, ec)) lock = std::make_unique<FolderLock>(options.out_dir);

  // Inputs first: every problem with them is reported before anything is written.
  const std::string model_path = ResolveModelPath(options.model);
  const ReconstructionModel model(ReadModel(model_path));
  summary.model_id = ModelId(model.model());
  ReconstructOptions reconstruct_options;
  ReconstructOptionsForMethod(options.method, &reconstruct_options);
  Timer read_timer;
  KeypointSequence sequence = ReadKeypoints(options.keypoints, options.format, options.read);
  reconstruct_options.keypoint_offsets =
      ResolveKeypointMapping(options.mapping, std::string(KeypointLayoutName(sequence.layout)), &summary.mapping_path);
  summary.tracking = AssignTracks(&sequence, options.tracking);
  CleanTracks(&sequence, options.tracking, &summary.tracking);
  summary.keypoint_frames = static_cast<int>(sequence.frames.size());
  std::map<int, const KeypointFrame*> by_frame;
  for (const KeypointFrame& f : sequence.frames) {
    by_frame[f.frame] = &f;
    summary.detections += static_cast<int>(f.people.size());
  }
  std::unique_ptr<VideoReader> reader;
  if (!options.video.empty()) reader = VideoReader::Open(options.video);
  summary.read_seconds = read_timer.Seconds();

  int width = 0, height = 0;
  double fps = options.fps > 0 ? options.fps : 25.0;
  if (reader) {
    width = reader->info().width;
    height = reader->info().height;
    if (options.fps <= 0 && reader->info().fps > 0) fps = reader->info().fps;
  } else {
    std::tie(width, height) = CanvasSize(sequence);
  }
  // Without a video every frame from the first keypoint frame to the last is
  // visited (and drawn), and a track's BVH has every frame of its span.
  if (!reader && !sequence.frames.empty()) {
    const int first = sequence.frames.front().frame, last = sequence.frames.back().frame;
    const int64_t span = int64_t{last} - first + 1;
    if (span > kMaxFrameSpan)
      throw InputError(options.keypoints,
                       fmt::format("the keypoint frames {} to {} span {} frames, more than the {} a clip may span "
                                   "without --video ({:.1f} h at {:g} fps): give the video, or split the keypoints",
                                   first, last, span, kMaxFrameSpan, kMaxFrameSpan / fps / 3600, fps));
  }
  BvhWriteOptions bvh_options;
  bvh_options.frame_time = 1.0 / fps;
  if (!bvh_options.Check(&why))
    throw InputError(options.video, fmt::format("a frame rate of {} fps is out of range (1/3600 to 1000): give --fps", fps));
  summary.width = width;
  summary.height = height;
  summary.fps = fps;
  const Eigen::Vector2d centre(width / 2.0, height / 2.0);

  // Outputs: the folder (locked, the outputs of an earlier run removed),
  // temporary names unique to this process, renamed at the end.
  CreateOutputFolder(options.out_dir);
  if (!lock) lock = std::make_unique<FolderLock>(options.out_dir);
  const fs::path out(options.out_dir);
  RemoveEarlierOutputs(out);
  const std::string csv_path = (out / "trajectories.csv").string();
  auto csv = std::make_unique<AtomicFileWriter>(csv_path);
  csv->Write(options.csv_wide ? [] {
    std::string h = "frame,time_s,track,status,reprojection_error";
    for (int l = 0; l < kNumJoints; ++l) h += fmt::format(",{0}_x,{0}_y,{0}_z,{0}_confidence", JointName(l));
    return h + "\n";
  }()
                           : std::string("frame,time_s,track,joint,x,y,z,confidence,reprojection_error\n"));
  bool overlay_failed = false, csv_failed = false;  // a write to it failed: it is not claimed
  std::unique_ptr<VideoWriter> writer;
  OverlayRenderer renderer(width, height, options.overlay);
  if (options.write_video)
    writer = VideoWriter::Open((out / "overlay.mp4").string(), renderer.output_width(), renderer.output_height(), fps,
                               options.encoder);

  // Frame order: the video's frames, or the keypoints' frame indices from the first to the last.
  int first_frame = 0, last_frame = -1;
  if (!sequence.frames.empty()) {
    first_frame = reader ? 0 : sequence.frames.front().frame;
    last_frame = sequence.frames.back().frame;
  }
  const int total = reader && reader->info().frame_count > 0 ? static_cast<int>(reader->info().frame_count)
                                                             : last_frame - first_frame + 1;

  std::map<int, TrackState> states;
  // Per track, its frames (the index from its first frame): a gap costs nothing.
  std::map<int, std::vector<BvhFrame>> bvh_frames;
  std::map<int, int> bvh_first;
  std::map<int, double> reprojection_sum;
  std::atomic<bool> stop{false};
  int next_frame = first_frame;
  int ordinal = 0;
  const int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Timer run_timer;

  // Finished jobs go back to a pool, so the frame buffers are reused instead
  // of allocated (and zeroed) for every frame.
  std::vector<JobPtr> pool;
  std::mutex pool_mutex;
  tbb::flow::graph g;
  tbb::flow::input_node<JobPtr> source(g, [&](tbb::flow_control& control) -> JobPtr {
    if (stop || g_stop_requested.load()) {
      summary.interrupted = g_stop_requested.load();
      control.stop();
      return {};
    }
    JobPtr job;
    {
      std::lock_guard<std::mutex> lock(pool_mutex);
      if (!pool.empty()) {
        job = std::move(pool.back());
        pool.pop_back();
      }
    }
    if (!job) job = std::make_shared<FrameJob>();
    job->people.clear();
    job->results.clear();
    if (reader) {
      if (!reader->Read(&job->image)) {
        control.stop();
        return {};
      }
      job->frame = static_cast<int>(reader->frames_read()) - 1;
      job->time_s = reader->frame_time_seconds();
    } else {
      if (next_frame > last_frame) {
        control.stop();
        return {};
      }
      job->frame = next_frame++;
      job->time_s = job->frame / fps;
      // Without the overlay a frame without keypoints has nothing to do: on
      // to the next keypoint frame (the writer counts the ones skipped).
      if (!writer) {
        const auto next = by_frame.upper_bound(job->frame);
        next_frame = next == by_frame.end() ? last_frame + 1 : next->first;
      }
    }
    job->ordinal = ordinal++;
    auto it = by_frame.find(job->frame);
    if (it != by_frame.end()) job->people = it->second->people;
    return job;
  });
  tbb::flow::limiter_node<JobPtr> limiter(g, static_cast<size_t>(options.max_frames_in_flight));
  // Frames are independent without the warm start, so reconstruction runs
  // on as many frames at once as the limiter lets through; with it, each
  // track continues from its own previous frame, one frame at a time.
  const size_t reconstruct_concurrency = options.warm_start ? tbb::flow::serial : tbb::flow::unlimited;
  tbb::flow::function_node<JobPtr, JobPtr> reconstruct(g, reconstruct_concurrency, [&](JobPtr job) {
    job->results.resize(job->people.size());
    tbb::parallel_for(size_t(0), job->people.size(), [&](size_t k) {
      const Detection& d = job->people[k];
      TrackResult& r = job->results[k];
      r.track = d.track;
      r.observed = d.observation;
      TrackState* state = options.warm_start ? &states.at(d.track) : nullptr;
      const bool warm = state && state->have_warm && job->frame - state->last_reconstructed_frame <= 2;
      ReconstructResult result;
      const auto start = std::chrono::steady_clock::now();
      r.ok = Reconstruct(reconstruct_options, model, d.observation, &result, warm ? &state->warm : nullptr);
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      r.status = r.ok ? "ok" : result.termination;
      if (r.ok) {
        r.joints_in_view = ToViewFrame(result.joints_in_model, result.camera, centre);
        r.scale = result.camera.scale;
        r.reprojection_error = result.reprojection_rmse;
        r.anchor = result.anchor_node;
        if (options.track_body) {
          r.fitted = reconstruct_options.keypoint_offsets
                         ? ToModelJoints(d.observation, result.camera, *reconstruct_options.keypoint_offsets)
                         : d.observation;
          r.body = FitBodyScales(result.joints_in_model, result.camera, r.fitted, BodyFitOptions{});
        }
      }
      if (state) {
        state->have_warm = r.ok;
        state->warm.anchor_node = result.anchor_node;
        state->warm.camera = result.camera;
        state->last_reconstructed_frame = job->frame;
      }
    });
    return job;
  });
  // Back in frame order for the smoothing.
  tbb::flow::sequencer_node<JobPtr> reorder(g, [](const JobPtr& job) { return static_cast<size_t>(job->ordinal); });
  tbb::flow::function_node<JobPtr, JobPtr> smooth(g, tbb::flow::serial, [&](JobPtr job) {
    // One body per track: every frame's bones get the model's lengths times
    // the track's scales so far (a running geometric mean, in frame order).
    if (options.track_body)
      for (TrackResult& r : job->results) {
        if (!r.ok) continue;
        TrackState& state = states.at(r.track);
        for (int g = 0; g < kNumBodyGroups; ++g) state.log_body_sum[g] += std::log(r.body[g]);
        ++state.body_frames;
        BodyScales body;
        for (int g = 0; g < kNumBodyGroups; ++g) body[g] = std::exp(state.log_body_sum[g] / state.body_frames);
        r.joints_in_view = WithBoneLengths(r.joints_in_view, model.model().skeleton.mean_bone_length(), body);
        r.reprojection_error = ViewReprojectionError(r.joints_in_view, r.scale, centre, r.fitted);
      }
    if (!options.smoothing) return job;
    for (TrackResult& r : job->results) {
      TrackState& state = states.at(r.track);
      if (r.ok) {
        const double dt = job->time_s - state.last_smoothed_time;
        for (int i = 0; i < kPoseDim; ++i) r.joints_in_view.data()[i] = state.filters[i].Filter(r.joints_in_view.data()[i], dt);
      } else {
        for (auto& f : state.filters) f.Reset();
      }
      state.last_smoothed_time = job->time_s;
    }
    return job;
  });
  tbb::flow::function_node<JobPtr, JobPtr> render(g, tbb::flow::unlimited, [&](JobPtr job) {
    if (!writer) return job;
    std::vector<TrackDrawing> drawings;
    for (const TrackResult& r : job->results) {
      TrackDrawing d;
      d.track = r.track;
      d.reconstructed = r.ok;
      d.observed = r.observed;
      d.joints_in_view = r.joints_in_view;
      if (r.ok)
        for (int l = 0; l < kNumJoints; ++l)
          d.reprojected.col(l) = ViewToImage(r.joints_in_view, l, r.scale, centre);
      drawings.push_back(d);
    }
    renderer.Render(job->image, drawings, job->frame, job->time_s, &job->rendered);
    return job;
  });
  tbb::flow::sequencer_node<JobPtr> sequencer(g, [](const JobPtr& job) { return static_cast<size_t>(job->ordinal); });
  std::string rows;
  int last_written_frame = first_frame - 1;
  tbb::flow::function_node<JobPtr, tbb::flow::continue_msg> write(g, tbb::flow::serial, [&](JobPtr job) {
    if (writer) {
      try {
        if (reader) writer->Write(job->rendered, job->time_s);  // the video's own timing
        else writer->Write(job->rendered);
      } catch (...) {
        overlay_failed = true;
        throw;
      }
    }
    if (!reader) {  // the frames without keypoints the source skipped
      summary.frames += job->frame - last_written_frame - 1;
      summary.frames_without_keypoints += job->frame - last_written_frame - 1;
      last_written_frame = job->frame;
    }
    ++summary.frames;
    if (reader) ++summary.video_frames;
    if (job->people.empty()) ++summary.frames_without_keypoints;
    const double t = job->time_s;
    rows.clear();
    for (const TrackResult& r : job->results) {
      TrackSummary& ts = summary.tracks[r.track];
      if (ts.frames == 0) ts.first_frame = job->frame;
      ts.last_frame = job->frame;
      ++ts.frames;
      if (!r.ok) ++ts.failed_frames;
      else reprojection_sum[r.track] += r.reprojection_error;
      summary.reconstruct_seconds += r.seconds;
      if (options.csv_wide) {
        rows += fmt::format("{},{:.4f},{},{},{}", job->frame, t, r.track, r.status, CsvNumber(r.reprojection_error));
        for (int l = 0; l < kNumJoints; ++l)
          rows += fmt::format(",{},{},{},{:.3f}", CsvNumber(r.joints_in_view(0, l)), CsvNumber(r.joints_in_view(1, l)),
                              CsvNumber(r.joints_in_view(2, l)), r.observed.weights[l]);
        rows += "\n";
      } else {
        for (int l = 0; l < kNumJoints; ++l)
          rows += fmt::format("{},{:.4f},{},{},{},{},{},{:.3f},{}\n", job->frame, t, r.track, JointName(l),
                              CsvNumber(r.joints_in_view(0, l)), CsvNumber(r.joints_in_view(1, l)),
                              CsvNumber(r.joints_in_view(2, l)), r.observed.weights[l], CsvNumber(r.reprojection_error));
      }
      auto [first, inserted] = bvh_first.try_emplace(r.track, job->frame);
      std::vector<BvhFrame>& frames = bvh_frames[r.track];
      const int index = job->frame - first->second;
      if (!frames.empty() && frames.back().index == index) frames.back().joints = r.joints_in_view;
      else frames.push_back({index, r.joints_in_view});
    }
    try {
      csv->Write(rows);
    } catch (...) {
      csv_failed = true;
      throw;
    }
    if (progress) progress(summary.frames, total, run_timer.Seconds());
    {
      std::lock_guard<std::mutex> lock(pool_mutex);
      pool.push_back(std::move(job));
    }
    return tbb::flow::continue_msg();
  });
  tbb::flow::make_edge(source, limiter);
  tbb::flow::make_edge(limiter, reconstruct);
  tbb::flow::make_edge(reconstruct, reorder);
  tbb::flow::make_edge(reorder, smooth);
  tbb::flow::make_edge(smooth, render);
  tbb::flow::make_edge(render, sequencer);
  tbb::flow::make_edge(sequencer, write);
  tbb::flow::make_edge(write, limiter.decrementer());
  for (const KeypointFrame& f : sequence.frames)
    for (const Detection& d : f.people) {
      auto [it, inserted] = states.try_emplace(d.track);
      if (inserted)
        for (auto& filter : it->second.filters) filter = OneEuroFilter(options.one_euro);
    }
  // A failure in any stage (a corrupt video frame, a full disk) cancels the
  // graph; the outputs are still closed up to the last frame written and
  // summary.json says "failed" with the reason, then the error goes on up.
  // Every error is kept (the first stopped the run), one per output.
  std::vector<std::exception_ptr> failures;
  std::vector<std::string> failure_messages;
  auto remember = [&](const std::exception& e) {
    failures.push_back(std::current_exception());
    failure_messages.push_back(e.what());
  };
  try {
    source.activate();
    g.wait_for_all();
  } catch (const std::exception& e) {
    remember(e);
  }

  // Close everything; rename into place. A failed output's temporary file is
  // removed first (on a full disk that makes room for the others).
  if (writer) {
    try {
      if (writer->frames_written() == 0) {
        // No frame: an MP4 without a video stream does not play.
        writer->Discard();
        summary.notes.push_back("no frames, so no overlay.mp4");
      } else {
        writer->Close();
        summary.outputs.push_back("overlay.mp4");
      }
    } catch (const std::exception& e) {
      if (!overlay_failed) remember(e);  // else its Write error is already kept
    }
  }
  if (csv_failed) {
    csv.reset();  // removes the temporary file (AtomicFileWriter already did)
  } else {
    try {
      csv->Commit();
      summary.outputs.push_back("trajectories.csv");
    } catch (const std::exception& e) {
      remember(e);
    }
    csv.reset();
  }
  const bool failed = !failures.empty();
  const bool keypoints_outside_frame =
      !sequence.extent.isEmpty() &&
      (sequence.extent.max().x() > width * 1.05 || sequence.extent.max().y() > height * 1.05 ||
       sequence.extent.min().x() < -0.05 * width || sequence.extent.min().y() < -0.05 * height);
  if (reader && !failed) {
    summary.video_truncated = reader->truncated();
    int first_beyond = -1;
    for (const KeypointFrame& f : sequence.frames)
      if (f.frame >= summary.video_frames) {
        if (first_beyond < 0) first_beyond = f.frame;
        ++summary.keypoint_frames_beyond_video;
      }
    if (summary.video_truncated)
      summary.warnings.push_back(fmt::format("{}: the video ends early (the file is cut short?): {} frames read",
                                             options.video, summary.video_frames));
    if (summary.video_frames == 1 && summary.keypoint_frames > 1)
      summary.warnings.push_back(fmt::format("{}: the video has a single frame (a still image?), the keypoints {} frames",
                                             options.video, summary.keypoint_frames));
    if (summary.keypoint_frames_beyond_video > 0)
      summary.warnings.push_back(fmt::format("{}: {} keypoint frames (from frame {}) are beyond the video's last "
                                             "frame ({}): ignored",
                                             options.keypoints, summary.keypoint_frames_beyond_video, first_beyond,
                                             summary.video_frames - 1));
    for (const std::string& w : reader->warnings()) summary.warnings.push_back(w);
  }
  if (reader && keypoints_outside_frame)
    summary.warnings.push_back(fmt::format("{}: the keypoints reach from ({:.0f}, {:.0f}) to ({:.0f}, {:.0f}) px, outside "
                                           "the {}x{} video: are they from a video of another size?",
                                           options.keypoints, sequence.extent.min().x(), sequence.extent.min().y(),
                                           sequence.extent.max().x(), sequence.extent.max().y(), width, height));
  for (const auto& [track, frames] : bvh_frames) {
    const std::string name = fmt::format("track_{}.bvh", track);
    try {
      WriteBvh((out / name).string(), frames, frames.back().index + 1, model.model().skeleton.mean_bone_length(),
               bvh_options);
      summary.outputs.push_back(name);
    } catch (const std::exception& e) {
      remember(e);
    }
  }
  for (auto& [track, ts] : summary.tracks) {
    const int good = ts.frames - ts.failed_frames;
    ts.mean_reprojection_error = good > 0 ? reprojection_sum[track] / good : kNaN;
  }
  summary.total_seconds = total_timer.Seconds();

  nlohmann::json j;
  j["status"] = failed ? "failed" : summary.interrupted ? "interrupted" : "complete";
  if (failed) {
    std::string error = failure_messages[0];
    for (size_t i = 1; i < failure_messages.size(); ++i) error += "; also " + failure_messages[i];
    j["error"] = error;
  }
  if (!summary.notes.empty()) j["notes"] = summary.notes;
  if (!summary.warnings.empty()) j["warnings"] = summary.warnings;
  j["model"] = {{"path", model_path}, {"id", summary.model_id}};
  j["options"] = {{"keypoints", options.keypoints},
                  {"format", std::string(KeypointFormatName(sequence.format))},
                  {"layout", std::string(KeypointLayoutName(sequence.layout))},
                  {"video", options.video},
                  {"method", options.method},
                  {"mapping", summary.mapping_path.empty() ? std::string("none") : summary.mapping_path},
                  {"min_confidence", options.read.min_confidence},
                  {"warm_start", options.warm_start},
                  {"smoothing", options.smoothing},
                  {"track_body", options.track_body},
                  {"one_euro_min_cutoff", options.one_euro.min_cutoff},
                  {"one_euro_beta", options.one_euro.beta},
                  {"crf", options.encoder.crf},
                  {"preset", options.encoder.preset},
                  {"csv_layout", options.csv_wide ? "wide" : "long"},
                  {"panel", options.overlay.panel},
                  {"max_frames_in_flight", options.max_frames_in_flight}};
  j["input"] = {{"keypoint_frames", summary.keypoint_frames}, {"detections", summary.detections},
                {"tracked_in_file", sequence.tracked}, {"video_frames", summary.video_frames},
                {"frames_without_keypoints", summary.frames_without_keypoints},
                {"keypoint_frames_beyond_video", summary.keypoint_frames_beyond_video},
                {"video_truncated", summary.video_truncated},
                {"keypoints_outside_frame", keypoints_outside_frame},
                {"width", width}, {"height", height},
                {"rotation_degrees", reader ? reader->info().rotation_degrees : 0},
                {"fps", fps}};
  j["tracking"] = {{"tracks", summary.tracking.tracks},           {"births", summary.tracking.births},
                   {"deaths", summary.tracking.deaths},           {"stitched", summary.tracking.stitched},
                   {"dropped_tracks", summary.tracking.dropped_tracks},
                   {"dropped_detections", summary.tracking.dropped_detections}};
  nlohmann::json tracks = nlohmann::json::object();
  for (const auto& [track, ts] : summary.tracks)
    tracks[std::to_string(track)] = {{"frames", ts.frames}, {"failed_frames", ts.failed_frames},
                                     {"first_frame", ts.first_frame}, {"last_frame", ts.last_frame},
                                     {"mean_reprojection_error_px", std::isfinite(ts.mean_reprojection_error)
                                                                        ? nlohmann::json(ts.mean_reprojection_error)
                                                                        : nlohmann::json(nullptr)}};
  j["tracks"] = tracks;
  j["timing"] = {{"total_seconds", summary.total_seconds}, {"read_seconds", summary.read_seconds},
                 {"reconstruct_cpu_seconds", summary.reconstruct_seconds}, {"frames", summary.frames},
                 {"frames_per_second", summary.frames / std::max(summary.total_seconds, 1e-9)}};
  j["outputs"] = summary.outputs;
  j["fingerprint"] = VideoFingerprint(options, model_path);  // what plcr batch compares to resume
  try {
    WriteFileAtomically((out / "summary.json").string(), j.dump(2) + "\n");
    summary.outputs.push_back("summary.json");
  } catch (const std::exception& e) {
    remember(e);
  }
  if (!failures.empty()) ThrowFailures(failures, failure_messages);
  return summary;
}

}  // namespace plcr
