#include "pipeline/video_pipeline.h"

#include "io/bvh_writer.h"
#include "io/model_file.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"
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
#include <fstream>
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
  double seconds = 0;
};

struct FrameJob {
  int ordinal = 0;  // 0, 1, 2, ... in processing order (the sequencer's key)
  int frame = 0;    // frame index of the video / keypoints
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
  int last_smoothed_frame = -1000;
};

std::string CsvNumber(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", v) : "nan"; }

std::atomic<bool> g_stop_requested{false};

// The q-quantile (linear between the nearest ranks) of v, reordering v.
double Quantile(std::vector<double>* v, double q) {
  const double rank = q * static_cast<double>(v->size() - 1);
  const size_t below = static_cast<size_t>(std::floor(rank));
  std::nth_element(v->begin(), v->begin() + below, v->end());
  const double low = (*v)[below];
  if (below + 1 >= v->size()) return low;
  const double high = *std::min_element(v->begin() + below + 1, v->end());
  return low + (rank - below) * (high - low);
}

// The largest of v that is at most q_hi + kCanvasFence * (q_hi - q_lo)
// (util/limits.h): the extent of v without the values far beyond all the others.
double RobustMax(std::vector<double> v) {
  const double low = Quantile(&v, kCanvasQuantileLow), high = Quantile(&v, kCanvasQuantileHigh);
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

bool VideoOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (keypoints.empty()) return fail("--keypoints is required");
  if (out_dir.empty()) return fail("--out is required");
  if (!(fps >= 0) || fps > 1000) return fail(fmt::format("--fps must be in [0, 1000], got {}", fps));
  if (max_frames_in_flight < 1) return fail("--max-frames-in-flight must be >= 1");
  if (threads < 0) return fail("--threads must be >= 0");
  ReconstructOptions r;
  if (!ReconstructOptionsForMethod(method, &r)) return fail("--method: unknown method '" + method + "'");
  std::string why;
  if (!read.Check(&why) || !tracking.Check(&why) || !encoder.Check(&why) || !overlay.Check(&why)) return fail(why);
  if (!(one_euro.min_cutoff > 0) || !(one_euro.beta >= 0)) return fail("One Euro parameters must be positive");
  return true;
}

VideoSummary RunVideoPipeline(const VideoOptions& options, const VideoProgress& progress) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("video", why);
  Timer total_timer;
  VideoSummary summary;

  // Inputs first: every problem with them is reported before anything is written.
  const std::string model_path = ResolveModelPath(options.model);
  const ReconstructionModel model(ReadModel(model_path));
  summary.model_id = ModelId(model.model());
  ReconstructOptions reconstruct_options;
  ReconstructOptionsForMethod(options.method, &reconstruct_options);
  Timer read_timer;
  KeypointSequence sequence = ReadKeypoints(options.keypoints, options.format, options.read);
  summary.tracking = AssignTracks(&sequence, options.tracking);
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
  summary.width = width;
  summary.height = height;
  summary.fps = fps;
  const Eigen::Vector2d centre(width / 2.0, height / 2.0);

  // Outputs: the folder, temporary names, renamed at the end.
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (!fs::is_directory(options.out_dir)) throw OutputError(options.out_dir, "cannot create the output folder");
  if (::access(options.out_dir.c_str(), W_OK) != 0) throw OutputError(options.out_dir, "the output folder is not writable");
  const fs::path out(options.out_dir);
  const std::string csv_path = (out / "trajectories.csv").string();
  std::ofstream csv(csv_path + ".part", std::ios::binary);
  if (!csv) throw OutputError(csv_path, "cannot write");
  csv << (options.csv_wide ? [] {
    std::string h = "frame,time_s,track,status,reprojection_error";
    for (int l = 0; l < kNumJoints; ++l) h += fmt::format(",{0}_x,{0}_y,{0}_z,{0}_confidence", JointName(l));
    return h + "\n";
  }()
                           : std::string("frame,time_s,track,joint,x,y,z,confidence,reprojection_error\n"));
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
    } else {
      if (next_frame > last_frame) {
        control.stop();
        return {};
      }
      job->frame = next_frame++;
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
    if (!options.smoothing) return job;
    for (TrackResult& r : job->results) {
      TrackState& state = states.at(r.track);
      if (r.ok) {
        const double dt = (job->frame - state.last_smoothed_frame) / fps;
        for (int i = 0; i < kPoseDim; ++i) r.joints_in_view.data()[i] = state.filters[i].Filter(r.joints_in_view.data()[i], dt);
      } else {
        for (auto& f : state.filters) f.Reset();
      }
      state.last_smoothed_frame = job->frame;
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
          d.reprojected.col(l) = Eigen::Vector2d(centre.x() + r.scale * r.joints_in_view(0, l),
                                                 centre.y() - r.scale * r.joints_in_view(1, l));
      drawings.push_back(d);
    }
    renderer.Render(job->image, drawings, job->frame, job->frame / fps, &job->rendered);
    return job;
  });
  tbb::flow::sequencer_node<JobPtr> sequencer(g, [](const JobPtr& job) { return static_cast<size_t>(job->ordinal); });
  std::string rows;
  int last_written_frame = first_frame - 1;
  tbb::flow::function_node<JobPtr, tbb::flow::continue_msg> write(g, tbb::flow::serial, [&](JobPtr job) {
    if (writer) writer->Write(job->rendered);
    if (!reader) {  // the frames without keypoints the source skipped
      summary.frames += job->frame - last_written_frame - 1;
      summary.frames_without_keypoints += job->frame - last_written_frame - 1;
      last_written_frame = job->frame;
    }
    ++summary.frames;
    if (reader) ++summary.video_frames;
    if (job->people.empty()) ++summary.frames_without_keypoints;
    const double t = job->frame / fps;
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
    csv << rows;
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
  std::exception_ptr failure;
  std::string failure_message;
  try {
    source.activate();
    g.wait_for_all();
  } catch (const std::exception& e) {
    failure = std::current_exception();
    failure_message = e.what();
  }
  auto remember = [&](const std::exception& e) {
    if (!failure) {
      failure = std::current_exception();
      failure_message = e.what();
    }
  };

  // Close everything; rename into place.
  if (writer) {
    try {
      writer->Close();
      summary.outputs.push_back("overlay.mp4");
    } catch (const std::exception& e) {
      remember(e);
    }
  }
  try {
    csv.close();
    if (!csv) throw OutputError(csv_path, "write failed (disk full?)");
    fs::rename(csv_path + ".part", csv_path, ec);
    if (ec) throw OutputError(csv_path, "cannot rename into place: " + ec.message());
    summary.outputs.push_back("trajectories.csv");
  } catch (const std::exception& e) {
    remember(e);
  }
  if (reader && !failure) {
    summary.video_truncated = reader->truncated();
    for (const KeypointFrame& f : sequence.frames)
      if (f.frame >= summary.video_frames) ++summary.keypoint_frames_beyond_video;
  }
  BvhWriteOptions bvh_options;
  bvh_options.frame_time = 1.0 / fps;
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
  j["status"] = failure ? "failed" : summary.interrupted ? "interrupted" : "complete";
  if (failure) j["error"] = failure_message;
  j["model"] = {{"path", model_path}, {"id", summary.model_id}};
  j["options"] = {{"keypoints", options.keypoints},
                  {"format", std::string(KeypointFormatName(sequence.format))},
                  {"layout", std::string(KeypointLayoutName(sequence.layout))},
                  {"video", options.video},
                  {"method", options.method},
                  {"min_confidence", options.read.min_confidence},
                  {"warm_start", options.warm_start},
                  {"smoothing", options.smoothing},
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
                {"keypoints_outside_frame", !sequence.extent.isEmpty() &&
                                                (sequence.extent.max().x() > width * 1.05 ||
                                                 sequence.extent.max().y() > height * 1.05)},
                {"width", width}, {"height", height},
                {"fps", fps}};
  j["tracking"] = {{"tracks", summary.tracking.tracks}, {"births", summary.tracking.births}, {"deaths", summary.tracking.deaths}};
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
  try {
    WriteFileAtomically((out / "summary.json").string(), j.dump(2) + "\n");
    summary.outputs.push_back("summary.json");
  } catch (const std::exception& e) {
    remember(e);
  }
  if (failure) std::rethrow_exception(failure);
  return summary;
}

}  // namespace plcr
