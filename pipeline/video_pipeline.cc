#include "pipeline/video_pipeline.h"

#include "io/mapping_file.h"
#include "reconstruct/body.h"

#include "io/bvh_writer.h"
#include "io/camera_metadata.h"
#include "io/keypoint_stream.h"
#include "io/model_file.h"
#include "pipeline/fingerprint.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"
#include "util/stats.h"
#include "util/text.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/flow_graph.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <optional>
#include <thread>
#include <tuple>
#include <unistd.h>
#include <utility>

namespace plcr {

namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr size_t kPathFrames = 300;  // the path drawn on the panel's floor: the last 300 frames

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
  // --frame world / camera: the pose (model frame, cm), where it is in the
  // camera, its joints there (metres, smoothed) and the waist's recent path on the floor.
  JointPositions joints_in_model = JointPositions::Constant(kNaN);
  PoseInCamera pose_in_camera;
  JointPositions joints_in_camera = JointPositions::Constant(kNaN);
  std::vector<Eigen::Vector2d> path_on_floor;
};

struct TrackState;

struct FrameJob {
  int ordinal = 0;  // 0, 1, 2, ... in processing order (the sequencer's key)
  int frame = 0;    // frame index of the video / keypoints
  // Presentation time, seconds: the video frame's timestamp from the first
  // frame's (variable frame rates kept), or frame / fps without a video.
  double time_s = 0;
  Image image;
  std::vector<Detection> people;
  std::vector<TrackState*> states;  // people[k]'s track (pointers into VideoRun::states_)
  // A stream: the tracks finished before this frame (no detection from it
  // on), closed by the writer once it has written this frame.
  std::vector<int> retired;
  std::vector<TrackResult> results;
  // --frame world: the world frame once the floor is estimated (set by the
  // serial smooth stage, in frame order; empty for the frames before).
  std::optional<WorldFrame> world;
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
  std::array<OneEuroFilter, kPoseDim> camera_filters;  // the joints in the camera, metres
  std::deque<Eigen::Vector2d> path;                    // the waist's recent (x, z) on the floor, cm
  double last_smoothed_time = -1e9;
  // The track's body: the running geometric mean of its frames' bone scales.
  std::array<double, kNumBodyGroups> log_body_sum{};
  int body_frames = 0;
};

// A value that rounds to zero is 0.0000, never -0.0000.
std::string CsvNumber(double v) { return std::isfinite(v) ? FormatFixed(v, 4) : "nan"; }

// -0.0 in summary.json is 0 (a value whose sign is rounding noise).
void ClearNegativeZeros(nlohmann::json* j) {
  if (j->is_number_float()) {
    if (j->get<double>() == 0) *j = 0.0;
    return;
  }
  if (j->is_structured())
    for (nlohmann::json& child : *j) ClearNegativeZeros(&child);
}

// The token of RequestVideoStop(): made before main, so the signal handler
// only stores to its (lock-free) flag.
const CancelToken g_process_stop;
std::atomic<bool>* const g_process_stop_flag = g_process_stop.flag();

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

void RequestVideoStop() { g_process_stop_flag->store(true, std::memory_order_relaxed); }
bool VideoStopRequested() { return g_process_stop.cancelled(); }
CancelToken ProcessVideoStopToken() { return g_process_stop; }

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
  if (!world.Check(error)) return false;
  if (out_dir.empty()) return fail("--out is required");
  // A BVH frame lasts at most an hour (BvhWriteOptions), the video encoder takes up to 1000 fps.
  if (!(fps == 0 || (fps >= 1.0 / 3600 && fps <= 1000)))
    return fail(fmt::format("--fps must be 0 (the video's rate, or 25) or in [1/3600, 1000], got {}", fps));
  if (max_frames_in_flight < 1 || max_frames_in_flight > 1024)
    return fail(fmt::format("--max-frames-in-flight must be in [1, 1024], got {}", max_frames_in_flight));
  if (follow && keypoints == "-") return fail("--follow reads a folder as it is written, not stdin (--keypoints -)");
  if (keypoints == "-" && video == "-") return fail("--keypoints - and --video - cannot both read stdin");
  if (stream_max_tracks < 0) return fail(fmt::format("--max-tracks must be >= 0 (0 = no cap), got {}", stream_max_tracks));
  if (stream_track_delay < 0 || stream_track_delay > 1000)
    return fail(fmt::format("--stream-track-delay must be in [0, 1000] frames, got {}", stream_track_delay));
  const bool stream_input = follow || keypoints == "-";
  if (stream_input && format != KeypointFormat::kAuto && format != KeypointFormat::kOpenPose)
    return fail(fmt::format("--format {}: a keypoint stream (--keypoints - or --follow) is OpenPose JSON",
                            KeypointFormatName(format)));
  if ((canvas_width == 0) != (canvas_height == 0) || canvas_width < 0 || canvas_height < 0 ||
      canvas_width > kMaxCanvasWidth || canvas_height > kMaxCanvasHeight)
    return fail(fmt::format("--canvas must be WxH with 1 <= W <= {} and 1 <= H <= {}, got {}x{}", kMaxCanvasWidth,
                            kMaxCanvasHeight, canvas_width, canvas_height));
  if (stream_input && video.empty() && canvas_width == 0)
    return fail("a keypoint stream (--keypoints - or --follow) without --video needs --canvas WxH, the size of the "
                "images the keypoints are in (the outputs' origin is the image centre)");
  if (threads < 0 || threads > 1024) return fail(fmt::format("--threads must be in [0, 1024], got {}", threads));
  ReconstructOptions r;
  std::string why;
  if (!ReconstructOptionsForMethod(method, &r, &why)) return fail("--method: " + why);
  if (!read.Check(&why) || !tracking.Check(&why) || !encoder.Check(&why) || !overlay.Check(&why) ||
      !stream.Check(&why))
    return fail(why);
  if (!(one_euro.min_cutoff > 0 && one_euro.min_cutoff <= 1000))
    return fail(fmt::format("--one-euro-min-cutoff must be in (0, 1000] Hz, got {:g}", one_euro.min_cutoff));
  if (!(one_euro.beta >= 0 && one_euro.beta <= 1000))
    return fail(fmt::format("--one-euro-beta must be in [0, 1000], got {:g}", one_euro.beta));
  return true;
}

namespace {

// The keypoint frames in frame order: a file read whole (tracked, stitched
// and cleaned over the whole sequence, as CleanTracks needs), or a stream
// (tracked online, frame by frame, as the frames arrive).
class KeypointFeed {
 public:
  explicit KeypointFeed(KeypointSequence sequence) : sequence_(std::move(sequence)) {
    frames_read_ = static_cast<int>(sequence_.frames.size());
    detections_ = sequence_.NumDetections();
    extent_ = sequence_.extent;
  }
  // A stream, tracked online with stitching at birth (OnlineTracker); with
  // track_delay > 0 every frame waits until track_delay later
  // frames have come, and a detection whose track has fewer than
  // tracking.min_track_frames detections by then is dropped (the online
  // --min-track-frames), the kept tracks renumbered 0, 1, ... in order.
  //
  // Memory and files stay bounded whatever the detections: a detection with
  // fewer than min_joints observed joints (too few to reconstruct) is
  // dropped before tracking (it would start a track of its own every frame),
  // at most max_tracks tracks are started (0 = no cap) and at most
  // kMaxLiveTracks live at once; the detections refused are counted.
  KeypointFeed(std::unique_ptr<KeypointStream> stream, const TrackingOptions& tracking, int track_delay,
               int min_joints, int max_tracks)
      : stream_(std::move(stream)),
        tracker_(std::in_place, StreamTracking(tracking, max_tracks), /*stitch=*/true),
        track_delay_(track_delay),
        min_track_frames_(tracking.min_track_frames),
        min_joints_(min_joints),
        max_tracks_(max_tracks) {
    extent_.setEmpty();
  }
  bool streaming() const { return stream_ != nullptr; }
  const KeypointSequence& sequence() const { return sequence_; }
  const KeypointStream* stream() const { return stream_.get(); }

  // The next frame (nullptr at the end); on a stream, waits for it.
  KeypointFrame* Peek() {
    if (!stream_) return next_ < sequence_.frames.size() ? &sequence_.frames[next_] : nullptr;
    while (!ended_ && (window_.empty() || window_.back().frame - window_.front().frame < track_delay_)) {
      std::optional<KeypointFrame> f = stream_->Next();
      if (!f) {
        ended_ = true;
        break;
      }
      ++frames_read_;
      detections_ += static_cast<int>(f->people.size());
      DropPoorDetections(&*f);
      tracker_->Assign(&*f);
      // Refused a track by a cap: dropped (counted by the tracker).
      f->people.erase(std::remove_if(f->people.begin(), f->people.end(), [](const Detection& d) { return d.track < 0; }),
                      f->people.end());
      for (const int id : tracker_->TakeRetired()) retired_.emplace_back(f->frame, id);
      for (const Detection& d : f->people) {
        if (!d.box.isEmpty()) extent_.extend(d.box);
        if (track_delay_ > 0) ++seen_[d.track];
      }
      window_.push_back(std::move(*f));
    }
    if (window_.empty()) return nullptr;
    if (!front_filtered_) DropShortTracks(&window_.front());
    front_filtered_ = true;
    return &window_.front();
  }
  void Pop() {
    if (!stream_) {
      ++next_;
    } else if (!window_.empty()) {
      window_.pop_front();
      front_filtered_ = false;
    }
  }
  // Keypoint frames at or after first: on a file, all of them (also those
  // already visited); on a stream, only those read ahead (reading on would
  // wait for a producer that may never stop).
  int CountFramesFrom(int first, int* first_beyond) {
    int n = 0;
    *first_beyond = -1;
    auto count = [&](const KeypointFrame& f) {
      if (f.frame < first) return;
      if (*first_beyond < 0) *first_beyond = f.frame;
      ++n;
    };
    if (stream_) {
      for (const KeypointFrame& f : window_) count(f);
    } else {
      for (const KeypointFrame& f : sequence_.frames) count(f);
    }
    return n;
  }
  KeypointLayout layout() const {
    return stream_ ? stream_->layout().value_or(KeypointLayout::kBody25) : sequence_.layout;
  }
  int frames_read() const { return frames_read_; }
  int detections() const { return detections_; }
  const Eigen::AlignedBox2d& extent() const { return extent_; }
  // The online tracker's counts (a stream), else those of AssignTracks + CleanTracks.
  TrackingSummary tracking(const TrackingSummary& offline) const {
    if (!tracker_) return offline;
    TrackingSummary s = tracker_->summary();
    if (track_delay_ > 0) {
      s.tracks = kept_tracks_;
      s.dropped_tracks = dropped_tracks_count_;
      s.dropped_detections = dropped_detections_;
    }
    s.poor_detections = poor_detections_;
    s.dropped_detections += poor_detections_ + s.capped_detections;
    return s;
  }
  // The output ids of the tracks finished (they have no detection from
  // `frame` on) as of the keypoint frame `frame`, each once; their
  // bookkeeping here is forgotten.
  std::vector<int> TakeRetired(int frame) {
    std::vector<int> out;
    while (!retired_.empty() && retired_.front().first <= frame) {
      const int id = retired_.front().second;
      retired_.pop_front();
      if (track_delay_ == 0) {
        out.push_back(id);
        continue;
      }
      seen_.erase(id);
      dropped_tracks_.erase(id);
      if (const auto it = new_id_.find(id); it != new_id_.end()) {
        out.push_back(it->second);
        new_id_.erase(it);
      }
    }
    return out;
  }
  // The tracker's caps (summary.json).
  int max_tracks() const { return max_tracks_; }

 private:
  KeypointSequence sequence_;
  size_t next_ = 0;
  // The frame's detections of tracks still short (fewer than
  // min_track_frames_ detections seen) dropped; the others renumbered.
  void DropShortTracks(KeypointFrame* frame) {
    if (track_delay_ == 0) return;
    std::vector<Detection> kept;
    for (Detection& d : frame->people) {
      if (seen_[d.track] < min_track_frames_) {
        if (dropped_tracks_.insert(d.track).second) ++dropped_tracks_count_;
        ++dropped_detections_;
        continue;
      }
      const auto [it, inserted] = new_id_.try_emplace(d.track, kept_tracks_);
      if (inserted) ++kept_tracks_;
      d.track = it->second;
      kept.push_back(std::move(d));
    }
    frame->people = std::move(kept);
  }

  // Detections too poor to reconstruct: dropped, counted.
  void DropPoorDetections(KeypointFrame* frame) {
    const auto poor = std::remove_if(frame->people.begin(), frame->people.end(), [&](const Detection& d) {
      int observed = 0;
      for (int j = 0; j < kNumJoints; ++j) observed += d.observation.weights[j] > 0 ? 1 : 0;
      return observed < min_joints_;
    });
    poor_detections_ += static_cast<int>(frame->people.end() - poor);
    frame->people.erase(poor, frame->people.end());
  }

  static TrackingOptions StreamTracking(TrackingOptions tracking, int max_tracks) {
    tracking.max_tracks = max_tracks;
    tracking.max_live_tracks = kMaxLiveTracks;
    return tracking;
  }

  std::unique_ptr<KeypointStream> stream_;
  std::optional<OnlineTracker> tracker_;
  std::deque<KeypointFrame> window_;  // read, tracked, not yet taken
  bool front_filtered_ = false;
  bool ended_ = false;
  int track_delay_ = 0, min_track_frames_ = 1;
  // Online --min-track-frames, per tracker id of a track not yet finished:
  // detections so far, the output id (in order of the first detection kept),
  // dropped; their counts over all tracks.
  std::map<int, int> seen_;
  std::map<int, int> new_id_;
  std::set<int> dropped_tracks_;
  int kept_tracks_ = 0, dropped_tracks_count_ = 0;
  int dropped_detections_ = 0;
  int min_joints_ = 0, poor_detections_ = 0, max_tracks_ = 0;
  std::deque<std::pair<int, int>> retired_;  // (keypoint frame, tracker id) of the tracks finished there
  int frames_read_ = 0, detections_ = 0;
  Eigen::AlignedBox2d extent_;
};

// Every error of a run, the first (it stopped the run) first.
struct Failures {
  std::vector<std::exception_ptr> errors;
  std::vector<std::string> messages;
  void Remember(const std::exception& e) {
    errors.push_back(std::current_exception());
    messages.push_back(e.what());
  }
  bool any() const { return !errors.empty(); }
};

// The files of a run in --out, written under temporary names and renamed
// into place by Close(); destroyed without Close() (an exception), nothing
// complete-looking is left: the temporaries are removed.
class VideoOutputs {
 public:
  // live: a run on a live source (a keypoint stream, a video pipe): a CSV
  // write that fails keeps the rows written before it (see CloseVideoAndCsv).
  VideoOutputs(const fs::path& out, const VideoOptions& options, double fps, const OverlayRenderer& renderer,
               const std::array<double, kNumBones>& bone_lengths, const BvhWriteOptions& bvh_options, bool live)
      : out_(out),
        csv_(std::make_unique<AtomicFileWriter>((out / "trajectories.csv").string())),
        live_(live),
        bone_lengths_(bone_lengths),
        bvh_options_(bvh_options) {
    if (live_) csv_->KeepFlushedOnFailure();
    // The view frame's columns are in cm (x, y, z), the world's and camera's in metres (x_m, y_m, z_m).
    const char* unit = options.world.frame == OutputFrame::kView ? "" : "_m";
    csv_->Write(options.csv_wide ? [unit] {
      std::string h = "frame,time_s,track,status,reprojection_error";
      for (int l = 0; l < kNumJoints; ++l) h += fmt::format(",{0}_x{1},{0}_y{1},{0}_z{1},{0}_confidence", JointName(l), unit);
      return h + "\n";
    }()
                                 : fmt::format("frame,time_s,track,joint,x{0},y{0},z{0},confidence,reprojection_error\n", unit));
    csv_->Flush();
    write_bvh_ = options.write_bvh;
    if (options.write_video) {
      EncoderOptions encoder = options.encoder;
      encoder.threads = options.threads;  // --threads N: N for x264 too (0: its own choice)
      video_ = VideoWriter::Open((out / "overlay.mp4").string(), renderer.output_width(), renderer.output_height(), fps,
                                 encoder);
    }
  }
  ~VideoOutputs() {
    if (video_ && !closed_) video_->Discard();
  }
  VideoOutputs(const VideoOutputs&) = delete;
  VideoOutputs& operator=(const VideoOutputs&) = delete;

  bool has_video() const { return video_ != nullptr; }
  // The overlay frame, at time_s (the video's own timing) or at the next 1/fps.
  void WriteVideoFrame(const Image& rendered, const double* time_s) {
    try {
      if (time_s) video_->Write(rendered, *time_s);
      else video_->Write(rendered);
    } catch (...) {
      video_failed_ = true;
      throw;
    }
  }
  // A frame's rows, flushed: a reader of the temporary file sees them at once.
  void WriteCsvRows(const std::string& rows) {
    try {
      csv_->Write(rows);
      csv_->Flush();
      if (!rows.empty()) ++csv_frames_;
    } catch (...) {
      csv_failed_ = true;
      throw;
    }
  }
  // A track's frame, to its BVH (written as it goes: memory does not grow with the stream).
  // A BVH whose write failed is dropped (its temporary removed) and not made
  // again: its error is reported once, no later frame starts it anew.
  void AddBvhFrame(int track, int frame, const JointPositions& joints) {
    if (!write_bvh_ || failed_bvh_.count(track)) return;
    try {
      auto it = bvh_.find(track);
      if (it == bvh_.end()) {
        const std::string path = (out_ / fmt::format("track_{}.bvh", track)).string();
        it = bvh_.emplace(track, Bvh{frame, std::make_unique<BvhStreamWriter>(path, bone_lengths_, bvh_options_)}).first;
      }
      it->second.writer->Add(frame - it->second.first_frame, joints);
      if (joints.allFinite()) it->second.reconstructed = true;
    } catch (...) {
      failed_bvh_.insert(track);
      bvh_.erase(track);
      throw;
    }
  }

  // A finished track's BVH, closed now (a stream: its buffer and temporary
  // are not kept to the end). Throws OutputError naming it.
  void CloseTrackBvh(int track, VideoSummary* summary) {
    const auto it = bvh_.find(track);
    if (it == bvh_.end()) return;
    const std::unique_ptr<BvhStreamWriter> writer = std::move(it->second.writer);
    const bool reconstructed = it->second.reconstructed;
    bvh_.erase(it);
    if (!reconstructed) {  // a BVH of the rest pose only would claim a motion; destroyed, nothing is left
      summary->notes.push_back(fmt::format("track {}: no frame could be reconstructed, so no track_{}.bvh", track, track));
      return;
    }
    writer->Close();
    summary->outputs.push_back(fmt::format("track_{}.bvh", track));
  }

  // The overlay and the CSV renamed into place (a failed one's temporary
  // removed first: on a full disk that makes room for the others). A live
  // run's CSV whose write failed is kept, complete up to the last frame
  // whose rows were all flushed: those rows came from a source that cannot
  // be read again.
  void CloseVideoAndCsv(VideoSummary* summary, Failures* failures) {
    closed_ = true;
    if (video_) {
      try {
        if (video_->frames_written() == 0) {
          // No frame: an MP4 without a video stream does not play.
          video_->Discard();
          summary->notes.push_back("no frames, so no overlay.mp4");
        } else {
          video_->Close();
          summary->outputs.push_back("overlay.mp4");
        }
      } catch (const std::exception& e) {
        if (!video_failed_) failures->Remember(e);  // else its Write error is already kept
      }
    }
    if (!csv_failed_) {
      try {
        csv_->Commit();
        summary->outputs.push_back("trajectories.csv");
      } catch (const std::exception& e) {
        failures->Remember(e);
      }
    } else if (live_) {
      try {
        const int64_t bytes = csv_->CommitKept();
        summary->outputs.push_back("trajectories.csv");
        summary->notes.push_back(fmt::format("trajectories.csv kept up to the write that failed ({} bytes, {} frames' "
                                             "rows, each frame whole)",
                                             bytes, csv_frames_));
      } catch (const std::exception& e) {
        failures->Remember(e);
      }
    }
    csv_.reset();  // a failed one's temporary file is removed (AtomicFileWriter)
  }
  void CloseBvhFiles(VideoSummary* summary, Failures* failures) {
    for (auto& [track, bvh] : bvh_) {
      if (!bvh.reconstructed) {  // a BVH of the rest pose only would claim a motion; destroyed, nothing is left
        summary->notes.push_back(fmt::format("track {}: no frame could be reconstructed, so no track_{}.bvh", track, track));
        continue;
      }
      try {
        bvh.writer->Close();
        summary->outputs.push_back(fmt::format("track_{}.bvh", track));
      } catch (const std::exception& e) {
        failures->Remember(e);
      }
    }
    bvh_.clear();
    if (!write_bvh_) summary->notes.push_back("--no-bvh, so no track_<id>.bvh");
  }

 private:
  fs::path out_;
  std::unique_ptr<AtomicFileWriter> csv_;
  std::unique_ptr<VideoWriter> video_;
  bool video_failed_ = false, csv_failed_ = false;  // a write to it failed: it is not claimed
  bool closed_ = false;
  bool live_ = false;
  int64_t csv_frames_ = 0;  // the writes of rows that were flushed
  bool write_bvh_ = true;
  std::array<double, kNumBones> bone_lengths_;
  BvhWriteOptions bvh_options_;
  struct Bvh {
    int first_frame = 0;  // the track's first frame: index 0 of its BVH
    std::unique_ptr<BvhStreamWriter> writer;
    bool reconstructed = false;  // a frame with finite joints was added
  };
  std::map<int, Bvh> bvh_;
  std::set<int> failed_bvh_;  // tracks whose BVH write failed (at most one per track, and it ends the run)
};

// One run of plcr video, phase by phase: OpenInputs, OpenOutputs, Process
// (the flow graph, whose node bodies are the *Frame members), CloseOutputs,
// WriteSummary.
class VideoRun {
 public:
  VideoRun(const VideoOptions& options, const VideoProgress& progress) : options_(options), progress_(progress) {}
  ~VideoRun() {
    if (!summary_reservation_.empty()) RemoveTemporaryFile(summary_reservation_);
  }
  VideoRun(const VideoRun&) = delete;
  VideoRun& operator=(const VideoRun&) = delete;

  VideoSummary Run() {
    std::string why;
    if (!options_.Check(&why)) throw OptionError("video", why);
    LockOutputFolder();
    OpenInputs();
    OpenOutputs();
    Process();
    CloseOutputs();
    WriteSummary();
    if (failures_.any()) ThrowFailures(failures_.errors, failures_.messages);
    return summary_;
  }

 private:
  bool streaming() const { return options_.keypoints == "-" || options_.follow; }

  // Before any work: no input is an output, and no other run writes into the
  // folder (a folder that does not exist yet is locked once it is made).
  void LockOutputFolder() {
    CheckInputsAreNotOutputs(options_);
    CheckOutputFolder(options_.out_dir);
    std::error_code ec;
    if (fs::is_directory(options_.out_dir, ec)) lock_ = std::make_unique<FolderLock>(options_.out_dir);
  }

  // Inputs first: every problem with them is reported before anything is written.
  void OpenInputs() {
    model_path_ = ResolveModelPath(options_.model);
    // Before anything is read: what the run is made from (an input that changes meanwhile shows as changed).
    input_fingerprints_ = VideoInputFingerprints(options_, model_path_);
    model_ = std::make_unique<ReconstructionModel>(ReadModel(model_path_));
    summary_.model_id = ModelId(model_->model());
    ReconstructOptionsForMethod(options_.method, &reconstruct_options_);
    // With the warm start frames go one at a time: a frame's PMP runs in parallel instead.
    reconstruct_options_.parallel_runs = options_.warm_start;
    Timer read_timer;
    if (streaming()) {
      // Without --video a frame beyond the span from the first is skipped (counted), not fatal.
      KeypointStreamOptions stream_options = options_.stream;
      if (options_.video.empty()) stream_options.max_frame_span = kMaxFrameSpan;
      std::unique_ptr<KeypointStream> stream =
          options_.follow ? FollowOpenPoseFolder(options_.keypoints, options_.read, stream_options, options_.cancel)
                          : OpenKeypointLineStream(STDIN_FILENO, "<stdin>", options_.read, stream_options,
                                                   options_.cancel);
      feed_ = std::make_unique<KeypointFeed>(std::move(stream), options_.tracking, options_.stream_track_delay,
                                             reconstruct_options_.min_observed_joints, options_.stream_max_tracks);
    } else {
      KeypointSequence sequence = ReadKeypoints(options_.keypoints, options_.format, options_.read);
      if (sequence.clamps.count > 0)
        summary_.warnings.push_back(PrintableText(fmt::format("{}: {}", options_.keypoints, sequence.clamps.Warning())));
      summary_.confidences_clamped = sequence.clamps.count;
      reconstruct_options_.keypoint_offsets = ResolveKeypointMapping(
          options_.mapping, std::string(KeypointLayoutName(sequence.layout)), &summary_.mapping_path);
      offline_tracking_ = AssignTracks(&sequence, options_.tracking);
      CleanTracks(&sequence, options_.tracking, &offline_tracking_);
      feed_ = std::make_unique<KeypointFeed>(std::move(sequence));
    }
    // --threads N: N for the decoder too (0: libavcodec's automatic).
    // A pipe or URL that stalls ends after --idle-timeout; a signal stops every read.
    if (!options_.video.empty()) {
      VideoReadOptions read;
      read.cancel = options_.cancel;
      read.idle_timeout_seconds = options_.stream.idle_timeout_seconds;
      try {
        reader_ = VideoReader::Open(options_.video, options_.threads, read);
      } catch (const InputError&) {
        if (!options_.cancel.cancelled()) throw;
        // Stopped before the video's header came: a run of no frames, "interrupted"
        // (the canvas stands in for the picture's size).
        summary_.interrupted = true;
      }
    }
    summary_.read_seconds = read_timer.Seconds();

    fps_ = options_.fps > 0 ? options_.fps : 25.0;
    if (reader_) {
      width_ = reader_->info().width;
      height_ = reader_->info().height;
      video_has_rate_ = reader_->info().fps > 0;
      if (options_.fps <= 0 && video_has_rate_) fps_ = reader_->info().fps;
    } else if (options_.canvas_width > 0) {
      width_ = options_.canvas_width;
      height_ = options_.canvas_height;
    } else {
      std::tie(width_, height_) = CanvasSize(feed_->sequence());
    }
    // Without a video every frame from the first keypoint frame to the last is
    // visited (and drawn), and a track's BVH has every frame of its span.
    const KeypointSequence& sequence = feed_->sequence();
    if (!reader_ && !sequence.frames.empty()) {
      const int first = sequence.frames.front().frame, last = sequence.frames.back().frame;
      CheckFrameSpan(first, last);
    }
    bvh_options_.frame_time = 1.0 / fps_;
    std::string why;
    if (!bvh_options_.Check(&why))
      throw InputError(options_.video, fmt::format("a frame rate of {} fps is out of range (1/3600 to 1000): give --fps", fps_));
    summary_.width = width_;
    summary_.height = height_;
    summary_.fps = fps_;
    centre_ = Eigen::Vector2d(width_ / 2.0, height_ / 2.0);
    WorldOptions world = options_.world;
    focal_from_ = world.focal_px > 0 ? std::string("--focal-px") : fmt::format("--fov-deg {:g}", world.fov_deg);
    if (world.focal_px <= 0 && world.focal_from_metadata && reader_) {
      std::error_code ec;
      // A regular file only: opening a named pipe would block (and take its bytes).
      if (fs::is_regular_file(options_.video, ec)) {
        const std::vector<CameraMetadataItem> metadata = ReadCameraMetadata(options_.video);
        if (const std::optional<Focal35mm> f = FindFocalLength35mm(metadata)) {
          world.focal_35mm_mm = f->millimetres;
          focal_from_ = fmt::format("the video's metadata: {} = {:g} mm (35 mm equivalent)", f->key, f->millimetres);
        } else if (const std::optional<CameraMetadataItem> bad = FindInvalidFocalLength35mm(metadata)) {
          summary_.warnings.push_back(PrintableText(fmt::format(
              "{}: the metadata's {} = '{}' is not a 35 mm-equivalent focal length ({:g} to {:g} mm): ignored, the "
              "focal length is from {}",
              options_.video, bad->key, bad->value, kMinFocalLength35mm, kMaxFocalLength35mm, focal_from_)));
        }
      }
    }
    intrinsics_ = IntrinsicsFor(world, width_, height_);
    if (options_.world.frame == OutputFrame::kWorld && !options_.world.ground) world_ = LevelCameraFrame();
    if (!sequence.frames.empty()) {
      first_frame_ = reader_ ? 0 : sequence.frames.front().frame;
      last_frame_ = sequence.frames.back().frame;
    }
    total_ = reader_ && reader_->info().frame_count > 0 ? static_cast<int>(reader_->info().frame_count)
             : streaming()                               ? 0
                                                         : last_frame_ - first_frame_ + 1;
  }

  void CheckFrameSpan(int first, int last) const {
    const int64_t span = int64_t{last} - first + 1;
    if (span > kMaxFrameSpan)
      throw InputError(options_.keypoints,
                       fmt::format("the keypoint frames {} to {} span {} frames, more than the {} a clip may span "
                                   "without --video ({:.1f} h at {:g} fps): give the video, or split the keypoints",
                                   first, last, span, kMaxFrameSpan, kMaxFrameSpan / fps_ / 3600, fps_));
  }

  // The folder (locked, the outputs of an earlier run removed), temporary
  // names unique to this process, renamed at the end.
  void OpenOutputs() {
    CreateOutputFolder(options_.out_dir);
    if (!lock_) lock_ = std::make_unique<FolderLock>(options_.out_dir);
    const fs::path out(options_.out_dir);
    RemoveEarlierOutputs(out);
    renderer_ = std::make_unique<OverlayRenderer>(width_, height_, options_.overlay);
    outputs_ = std::make_unique<VideoOutputs>(out, options_, fps_, *renderer_, model_->model().skeleton.mean_bone_length(),
                                             bvh_options_, live());
    // A live run's summary.json must be written even when the disk fills up
    // during the run (it says what was kept): its room is reserved now.
    if (live()) {
      const std::string summary = (out / "summary.json").string();
      if (ReserveAtomicWrite(summary, SummaryReserveBytes())) summary_reservation_ = AtomicTemporaryPath(summary);
    }
  }

  // A live source: rows lost on a failure could not be made again.
  bool live() const { return streaming() || IsVideoPipeOrUrl(options_.video); }
  // About what summary.json takes with every track the caps allow.
  int64_t SummaryReserveBytes() const {
    const int64_t tracks = options_.stream_max_tracks > 0 ? options_.stream_max_tracks : 1000;
    return std::min<int64_t>(int64_t{1} << 20, (int64_t{16} << 10) + 200 * tracks);
  }

  // A stream's keypoint mapping, once its layout is known (the first person):
  // in the source, before the frame goes on to be reconstructed.
  void ResolveStreamMapping(const KeypointFrame& frame) {
    if (mapping_resolved_ || frame.people.empty()) return;
    mapping_resolved_ = true;
    reconstruct_options_.keypoint_offsets = ResolveKeypointMapping(
        options_.mapping, std::string(KeypointLayoutName(feed_->layout())), &summary_.mapping_path);
  }

  // Moves the next keypoint frame's people into job if it is frame `frame`.
  void AttachPeople(int frame, FrameJob* job) {
    KeypointFrame* next = feed_->Peek();
    while (next && next->frame < frame) {  // not in a sorted file or a stream; kept for safety
      feed_->Pop();
      next = feed_->Peek();
    }
    if (!next || next->frame != frame) return;
    if (streaming()) ResolveStreamMapping(*next);
    job->people = std::move(next->people);
    feed_->Pop();
  }

  // The per-track state of every detection of the job (made here, in the
  // serial source, so that the later stages only follow the pointers).
  void AttachStates(FrameJob* job) {
    job->states.clear();
    std::lock_guard<std::mutex> lock(states_mutex_);  // the writer erases the finished tracks' states
    for (const Detection& d : job->people) {
      auto [it, inserted] = states_.try_emplace(d.track);
      if (inserted) {
        for (auto& filter : it->second.filters) filter = OneEuroFilter(options_.one_euro);
        // The same filter on metres: beta scales with the speed's unit.
        OneEuroParameters metres = options_.one_euro;
        metres.beta /= kMetresPerModelUnit;
        for (auto& filter : it->second.camera_filters) filter = OneEuroFilter(metres);
      }
      job->states.push_back(&it->second);
    }
  }

  JobPtr TakeJob() {
    JobPtr job;
    {
      std::lock_guard<std::mutex> lock(pool_mutex_);
      if (!pool_.empty()) {
        job = std::move(pool_.back());
        pool_.pop_back();
      }
    }
    if (!job) job = std::make_shared<FrameJob>();
    job->people.clear();
    job->results.clear();
    return job;
  }

  // Source (serial): the next video frame with its detections, or the next
  // keypoint frame index.
  JobPtr NextFrame(tbb::flow_control& control) {
    if (options_.cancel.cancelled()) {
      summary_.interrupted = true;
      control.stop();
      return {};
    }
    JobPtr job = TakeJob();
    if (reader_) {
      if (!reader_->Read(&job->image)) {
        if (options_.cancel.cancelled()) summary_.interrupted = true;  // a read the cancel broke off
        control.stop();
        return {};
      }
      job->frame = static_cast<int>(reader_->frames_read()) - 1;
      // A stream without a frame rate (a raw H.264 pipe) has no timestamps
      // worth keeping either: its frames are frame / fps (--fps, else 25) apart.
      job->time_s = video_has_rate_ ? reader_->frame_time_seconds() : job->frame / fps_;
      AttachPeople(job->frame, job.get());
    } else {
      const KeypointFrame* next = feed_->Peek();
      if (options_.cancel.cancelled()) {  // the stream ended because of the cancel
        summary_.interrupted = true;
        control.stop();
        return {};
      }
      if (!next) {
        control.stop();
        return {};
      }
      if (job_count_ == 0) {
        first_frame_ = next->frame;
        next_frame_ = next->frame;
      }
      if (streaming()) CheckFrameSpan(first_frame_, next->frame);
      // Without the overlay a frame without keypoints has nothing to do: on
      // to the next keypoint frame (the writer counts the ones skipped).
      job->frame = outputs_->has_video() ? next_frame_++ : next->frame;
      job->time_s = job->frame / fps_;
      AttachPeople(job->frame, job.get());
    }
    AttachStates(job.get());
    job->retired.clear();
    if (streaming()) job->retired = feed_->TakeRetired(job->frame);
    job->ordinal = job_count_++;
    return job;
  }

  // Reconstruct (frames in parallel, or one at a time with the warm start;
  // a frame's tracks in parallel).
  JobPtr ReconstructFrame(JobPtr job) {
    job->results.resize(job->people.size());
    tbb::parallel_for(size_t(0), job->people.size(), [&](size_t k) { ReconstructTrack(*job, k); });
    return job;
  }

  void ReconstructTrack(FrameJob& job, size_t k) {
    const Detection& d = job.people[k];
    TrackResult& r = job.results[k];
    r.track = d.track;
    r.observed = d.observation;
    TrackState* state = options_.warm_start ? job.states[k] : nullptr;
    const bool warm = state && state->have_warm && job.frame - state->last_reconstructed_frame <= 2;
    ReconstructResult result;
    const auto start = std::chrono::steady_clock::now();
    r.ok = Reconstruct(reconstruct_options_, *model_, d.observation, &result, warm ? &state->warm : nullptr);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    r.status = r.ok ? "ok" : TerminationName(result.termination);
    if (r.ok) {
      r.joints_in_view = ToViewFrame(result.joints_in_model, result.camera, centre_);
      r.scale = result.camera.scale;
      r.reprojection_error = result.reprojection_rmse;
      r.anchor = result.anchor_node;
      r.joints_in_model = result.joints_in_model;
      if (options_.track_body || options_.world.frame != OutputFrame::kView)
        r.fitted = reconstruct_options_.keypoint_offsets
                       ? ToModelJoints(d.observation, result.camera, *reconstruct_options_.keypoint_offsets)
                       : d.observation;
      if (options_.track_body) r.body = FitBodyScales(result.joints_in_model, result.camera, r.fitted, BodyFitOptions{});
      if (options_.world.frame != OutputFrame::kView)
        r.pose_in_camera = PlaceInCamera(options_.world, intrinsics_, result.joints_in_model, result.camera, r.fitted);
    }
    if (state) {
      state->have_warm = r.ok;
      state->warm.anchor_node = result.anchor_node;
      state->warm.camera = result.camera;
      state->warm.score = result.score;
      state->last_reconstructed_frame = job.frame;
    }
  }

  // Smooth (serial, in frame order): one body per track, then One Euro.
  JobPtr SmoothFrame(JobPtr job) {
    // One body per track: every frame's bones get the model's lengths times
    // the track's scales so far (a running geometric mean, in frame order).
    if (options_.track_body)
      for (size_t k = 0; k < job->results.size(); ++k) {
        TrackResult& r = job->results[k];
        if (!r.ok) continue;
        TrackState& state = *job->states[k];
        for (int g = 0; g < kNumBodyGroups; ++g) state.log_body_sum[g] += std::log(r.body[g]);
        ++state.body_frames;
        BodyScales body;
        for (int g = 0; g < kNumBodyGroups; ++g) body[g] = std::exp(state.log_body_sum[g] / state.body_frames);
        r.joints_in_view = WithBoneLengths(r.joints_in_view, model_->model().skeleton.mean_bone_length(), body);
        r.joints_in_model = WithBoneLengths(r.joints_in_model, model_->model().skeleton.mean_bone_length(), body);
        r.reprojection_error = ViewReprojectionError(r.joints_in_view, r.scale, centre_, r.fitted);
      }
    const bool placed = options_.world.frame != OutputFrame::kView;
    if (placed)
      for (TrackResult& r : job->results)
        if (r.ok) r.joints_in_camera = JointsInCamera(r.joints_in_model, r.pose_in_camera);
    if (options_.smoothing)
      for (size_t k = 0; k < job->results.size(); ++k) {
        TrackResult& r = job->results[k];
        TrackState& state = *job->states[k];
        if (r.ok) {
          const double dt = job->time_s - state.last_smoothed_time;
          for (int i = 0; i < kPoseDim; ++i) r.joints_in_view.data()[i] = state.filters[i].Filter(r.joints_in_view.data()[i], dt);
          if (placed)
            for (int i = 0; i < kPoseDim; ++i)
              r.joints_in_camera.data()[i] = state.camera_filters[i].Filter(r.joints_in_camera.data()[i], dt);
        } else {
          for (auto& f : state.filters) f.Reset();
          for (auto& f : state.camera_filters) f.Reset();
        }
        state.last_smoothed_time = job->time_s;
      }
    if (options_.world.frame == OutputFrame::kWorld) PlaceInWorld(job.get());
    return job;
  }

  // --frame world (serial, in frame order): the floor from the first
  // ground_frames poses, then the job's world frame and each track's path.
  void PlaceInWorld(FrameJob* job) {
    if (!world_) {
      for (const TrackResult& r : job->results)
        if (r.ok) ground_.Add(r.pose_in_camera.camera_from_model, r.joints_in_camera);
      if (ground_.frames() >= options_.world.ground_frames) world_ = ground_.Estimate();
    }
    job->world = world_;
    if (!world_) return;
    for (size_t k = 0; k < job->results.size(); ++k) {
      TrackResult& r = job->results[k];
      if (!r.ok) continue;
      std::deque<Eigen::Vector2d>& path = job->states[k]->path;
      const Eigen::Vector3d waist = world_->ToWorld(Eigen::Vector3d(r.joints_in_camera.col(kWaist))) / kMetresPerModelUnit;
      path.emplace_back(waist.x(), waist.z());
      if (path.size() > kPathFrames) path.pop_front();
      r.path_on_floor.assign(path.begin(), path.end());
    }
  }

  // Render (parallel): the overlay frame.
  JobPtr RenderFrame(JobPtr job) {
    if (!outputs_->has_video()) return job;
    std::vector<TrackDrawing> drawings;
    for (const TrackResult& r : job->results) {
      TrackDrawing d;
      d.track = r.track;
      d.reconstructed = r.ok;
      d.observed = r.observed;
      d.joints_in_view = r.joints_in_view;
      if (r.ok)
        for (int l = 0; l < kNumJoints; ++l) d.reprojected.col(l) = ViewToImage(r.joints_in_view, l, r.scale, centre_);
      if (r.ok && job->world) {  // the panel in the world frame: the floor and the paths
        d.in_world = true;
        d.joints_in_view = job->world->ToWorld(r.joints_in_camera) / kMetresPerModelUnit;
        d.path_on_floor = r.path_on_floor;
      }
      drawings.push_back(d);
    }
    renderer_->Render(job->image, drawings, job->frame, job->time_s, &job->rendered);
    return job;
  }

  // Write (serial, in frame order): video frame, CSV rows, BVH frames, the
  // counts; the frame's buffers back to the pool.
  tbb::flow::continue_msg WriteFrame(JobPtr job) {
    if (outputs_->has_video()) outputs_->WriteVideoFrame(job->rendered, video_has_rate_ ? &job->time_s : nullptr);
    const double t = job->time_s;
    rows_.clear();
    for (const TrackResult& r : job->results) WriteCoordinates(job->frame, t, r, job->world);
    outputs_->WriteCsvRows(rows_);
    // Counted once its rows are out (a live run's kept CSV and the summary agree on a failure).
    if (!reader_) {  // the frames without keypoints the source skipped
      if (summary_.frames == 0) last_written_frame_ = first_frame_ - 1;
      summary_.frames += job->frame - last_written_frame_ - 1;
      summary_.frames_without_keypoints += job->frame - last_written_frame_ - 1;
      last_written_frame_ = job->frame;
    }
    ++summary_.frames;
    if (reader_) ++summary_.video_frames;
    if (job->people.empty()) ++summary_.frames_without_keypoints;
    for (const TrackResult& r : job->results) {
      TrackSummary& ts = summary_.tracks[r.track];
      if (ts.frames == 0) ts.first_frame = job->frame;
      ts.last_frame = job->frame;
      ++ts.frames;
      if (!r.ok) ++ts.failed_frames;
      else reprojection_sum_[r.track] += r.reprojection_error;
      summary_.reconstruct_seconds += r.seconds;
    }
    RetireTracks(job->retired);
    if (progress_) progress_(summary_.frames, total_, run_timer_.Seconds());
    {
      std::lock_guard<std::mutex> lock(pool_mutex_);
      pool_.push_back(std::move(job));
    }
    return tbb::flow::continue_msg();
  }

  // A stream's finished tracks (writer, in frame order: every frame of theirs
  // is written): their BVH closed and their state freed, so memory and open
  // files follow the live tracks, not all the tracks of the stream. With
  // --frame world they wait while rows wait for the floor.
  void RetireTracks(const std::vector<int>& retired) {
    retiring_.insert(retiring_.end(), retired.begin(), retired.end());
    if (!pending_.empty() || retiring_.empty()) return;
    std::vector<int> ids = std::move(retiring_);
    retiring_.clear();
    {
      std::lock_guard<std::mutex> lock(states_mutex_);
      for (const int id : ids) states_.erase(id);
    }
    for (const int id : ids) outputs_->CloseTrackBvh(id, &summary_);
  }

  // A track's CSV rows and BVH frame in the output frame. --frame world
  // before the floor is known: kept (without the images) until it is, or until the end.
  void WriteCoordinates(int frame, double t, const TrackResult& r, const std::optional<WorldFrame>& world) {
    switch (options_.world.frame) {
      case OutputFrame::kView:
        AppendCsvRows(frame, t, r, r.joints_in_view);
        outputs_->AddBvhFrame(r.track, frame, r.joints_in_view);
        return;
      case OutputFrame::kCamera:
        AppendCsvRows(frame, t, r, r.joints_in_camera);
        // The BVH is y up: the camera frame turned so (cm).
        outputs_->AddBvhFrame(r.track, frame, level_camera_.ToWorld(r.joints_in_camera) / kMetresPerModelUnit);
        return;
      case OutputFrame::kWorld:
        if (!world) {
          pending_.push_back({frame, t, r});
          return;
        }
        FlushPending(*world);
        const JointPositions in_world = world->ToWorld(r.joints_in_camera);
        AppendCsvRows(frame, t, r, in_world);
        outputs_->AddBvhFrame(r.track, frame, in_world / kMetresPerModelUnit);
        return;
    }
  }

  // The rows kept while the floor was not known, in the world frame now.
  void FlushPending(const WorldFrame& world) {
    std::vector<PendingRows> pending = std::move(pending_);
    pending_.clear();
    for (const PendingRows& p : pending) {
      const JointPositions in_world = world.ToWorld(p.result.joints_in_camera);
      AppendCsvRows(p.frame, p.time_s, p.result, in_world);
      outputs_->AddBvhFrame(p.result.track, p.frame, in_world / kMetresPerModelUnit);
    }
  }

  void AppendCsvRows(int frame, double t, const TrackResult& r, const JointPositions& joints) {
    if (options_.csv_wide) {
      rows_ += fmt::format("{},{:.4f},{},{},{}", frame, t, r.track, r.status, CsvNumber(r.reprojection_error));
      for (int l = 0; l < kNumJoints; ++l)
        rows_ += fmt::format(",{},{},{},{:.3f}", CsvNumber(joints(0, l)), CsvNumber(joints(1, l)), CsvNumber(joints(2, l)),
                             r.observed.weights[l]);
      rows_ += "\n";
      return;
    }
    for (int l = 0; l < kNumJoints; ++l)
      rows_ += fmt::format("{},{:.4f},{},{},{},{},{},{:.3f},{}\n", frame, t, r.track, JointName(l), CsvNumber(joints(0, l)),
                           CsvNumber(joints(1, l)), CsvNumber(joints(2, l)), r.observed.weights[l],
                           CsvNumber(r.reprojection_error));
  }

  // The flow graph, in a task arena of --threads slots:
  //   source -> limiter -> reconstruct -> sequencer -> smooth -> render -> sequencer -> write.
  // A failure in any stage (a corrupt video frame, a full disk) cancels the
  // graph; the outputs are still closed up to the last frame written.
  void Process() {
    int threads = options_.threads > 0 ? options_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    // A stream's source waits for the next frame in one slot: one more for the work.
    if (streaming()) threads = std::max(threads, 2);
    tbb::task_arena arena(threads);
    run_timer_.Restart();
    try {
      arena.execute([&] { RunGraph(); });
    } catch (const std::exception& e) {
      failures_.Remember(e);
    }
  }

  void RunGraph() {
    tbb::flow::graph g;
    tbb::flow::input_node<JobPtr> source(g, [this](tbb::flow_control& control) { return NextFrame(control); });
    tbb::flow::limiter_node<JobPtr> limiter(g, static_cast<size_t>(options_.max_frames_in_flight));
    // Frames are independent without the warm start, so reconstruction runs
    // on as many frames at once as the limiter lets through; with it, each
    // track continues from its own previous frame, one frame at a time.
    const size_t reconstruct_concurrency = options_.warm_start ? tbb::flow::serial : tbb::flow::unlimited;
    tbb::flow::function_node<JobPtr, JobPtr> reconstruct(g, reconstruct_concurrency,
                                                         [this](JobPtr job) { return ReconstructFrame(std::move(job)); });
    auto by_ordinal = [](const JobPtr& job) { return static_cast<size_t>(job->ordinal); };
    tbb::flow::sequencer_node<JobPtr> reorder(g, by_ordinal);  // back in frame order for the smoothing
    tbb::flow::function_node<JobPtr, JobPtr> smooth(g, tbb::flow::serial,
                                                    [this](JobPtr job) { return SmoothFrame(std::move(job)); });
    tbb::flow::function_node<JobPtr, JobPtr> render(g, tbb::flow::unlimited,
                                                    [this](JobPtr job) { return RenderFrame(std::move(job)); });
    tbb::flow::sequencer_node<JobPtr> sequencer(g, by_ordinal);
    tbb::flow::function_node<JobPtr, tbb::flow::continue_msg> write(
        g, tbb::flow::serial, [this](JobPtr job) { return WriteFrame(std::move(job)); });
    tbb::flow::make_edge(source, limiter);
    tbb::flow::make_edge(limiter, reconstruct);
    tbb::flow::make_edge(reconstruct, reorder);
    tbb::flow::make_edge(reorder, smooth);
    tbb::flow::make_edge(smooth, render);
    tbb::flow::make_edge(render, sequencer);
    tbb::flow::make_edge(sequencer, write);
    tbb::flow::make_edge(write, limiter.decrementer());
    source.activate();
    g.wait_for_all();
  }

  // A keypoint folder still growing, a file rewritten mid-run: the outputs are of
  // the inputs as they were read, and summary.json's fingerprint says so (it was
  // taken before the reading), so that a batch resume runs the clip again.
  void WarnOfInputsChangedDuringTheRun() {
    if (feed_->streaming()) return;  // a stream's input is expected to change
    const nlohmann::json now = VideoInputFingerprints(options_, model_path_);
    for (size_t i = 0; i < now.size() && i < input_fingerprints_.size(); ++i)
      if (now[i] != input_fingerprints_[i])
        summary_.warnings.push_back(fmt::format(
            "{}: the {} changed while this run read it: the outputs are of it as it was when the run started",
            now[i].value("path", ""), now[i].value("role", "input")));
  }

  // Close everything; rename into place; the warnings about the inputs.
  void CloseOutputs() {
    // --frame world with fewer poses than --ground-frames: the floor from all of them.
    if (!pending_.empty()) {
      if (!world_) world_ = ground_.Estimate();
      rows_.clear();
      FlushPending(world_ ? *world_ : LevelCameraFrame());
      try {
        outputs_->WriteCsvRows(rows_);
      } catch (const std::exception& e) {
        failures_.Remember(e);
      }
    }
    outputs_->CloseVideoAndCsv(&summary_, &failures_);
    const bool failed = failures_.any();
    const Eigen::AlignedBox2d& extent = feed_->extent();
    keypoints_outside_frame_ =
        !extent.isEmpty() && (extent.max().x() > width_ * 1.05 || extent.max().y() > height_ * 1.05 ||
                              extent.min().x() < -0.05 * width_ || extent.min().y() < -0.05 * height_);
    if (reader_ && !failed && !(feed_->streaming() && summary_.interrupted)) {
      // Interrupted, the video was not read to its end: nothing is known of its length, or of what lies beyond it.
      const bool read_to_end = !summary_.interrupted;
      summary_.video_truncated = read_to_end && reader_->truncated();
      int first_beyond = -1;
      summary_.keypoint_frames_beyond_video =
          read_to_end ? feed_->CountFramesFrom(summary_.video_frames, &first_beyond) : 0;
      if (summary_.video_truncated)
        summary_.warnings.push_back(fmt::format("{}: the video ends early (the file is cut short?): {} read",
                                                options_.video, Plural(summary_.video_frames, "frame")));
      if (read_to_end && summary_.video_frames == 1 && feed_->frames_read() > 1)
        summary_.warnings.push_back(fmt::format("{}: the video has a single frame (a still image?), the keypoints {}",
                                                options_.video, Plural(feed_->frames_read(), "frame")));
      if (summary_.keypoint_frames_beyond_video > 0)
        summary_.warnings.push_back(fmt::format("{}: {} (from frame {}) {} beyond the video's last "
                                                "frame ({}): ignored",
                                                options_.keypoints,
                                                Plural(summary_.keypoint_frames_beyond_video, "keypoint frame"),
                                                first_beyond, summary_.keypoint_frames_beyond_video == 1 ? "is" : "are",
                                                summary_.video_frames - 1));
      for (const std::string& w : reader_->warnings()) summary_.warnings.push_back(w);
    }
    if (reader_ && reader_->timed_out())
      summary_.warnings.push_back(fmt::format("{}: no video data for {:g} s (--idle-timeout): the video was ended there "
                                              "({} frames)",
                                              options_.video, options_.stream.idle_timeout_seconds,
                                              summary_.video_frames));
    if (reader_ && keypoints_outside_frame_)
      summary_.warnings.push_back(fmt::format("{}: the keypoints reach from ({:.0f}, {:.0f}) to ({:.0f}, {:.0f}) px, outside "
                                              "the {}x{} video: are they from a video of another size?",
                                              options_.keypoints, extent.min().x(), extent.min().y(), extent.max().x(),
                                              extent.max().y(), width_, height_));
    WarnOfInputsChangedDuringTheRun();
    if (const KeypointStream* stream = feed_->stream()) {
      const KeypointStreamStats& st = stream->stats();
      if (st.skipped > 0)
        summary_.warnings.push_back(fmt::format("{}: {} of {} {} skipped (first: {})", stream->source(), st.skipped,
                                                st.lines, options_.follow ? "files" : "lines", st.skips.front()));
      if (st.idle_timeout)
        summary_.warnings.push_back(fmt::format("{}: no new keypoints for {:g} s (--idle-timeout): the stream was ended "
                                                "there",
                                                stream->source(), options_.stream.idle_timeout_seconds));
      if (st.folder_removed)
        summary_.warnings.push_back(fmt::format("{}: the followed folder was removed: the stream was ended there",
                                                stream->source()));
      const TrackingSummary tracking = feed_->tracking(offline_tracking_);
      if (tracking.poor_detections > 0)
        summary_.warnings.push_back(fmt::format("{}: {} detections with fewer than {} observed joints (too few to "
                                                "reconstruct) dropped",
                                                stream->source(), tracking.poor_detections,
                                                reconstruct_options_.min_observed_joints));
      if (tracking.capped_detections > 0)
        summary_.warnings.push_back(fmt::format("{}: {} detections dropped: a new track would have been more than "
                                                "--max-tracks {} in all or {} at once",
                                                stream->source(), tracking.capped_detections,
                                                options_.stream_max_tracks, kMaxLiveTracks));
      const std::string stitching =
          options_.tracking.stitch_max_gap > 0
              ? fmt::format("a new detection continues a track last seen at most --track-stitch-gap {} frames before",
                            options_.tracking.stitch_max_gap)
              : std::string("no stitching");
      summary_.notes.push_back(
          options_.stream_track_delay > 0
              ? fmt::format("tracking online (a stream): {}; --min-track-frames within --stream-track-delay {} frames",
                            stitching, options_.stream_track_delay)
              : fmt::format("tracking online (a stream): {}; no --min-track-frames", stitching));
    }
    summary_.keypoint_frames = feed_->frames_read();
    summary_.detections = feed_->detections();
    summary_.tracking = feed_->tracking(offline_tracking_);
    outputs_->CloseBvhFiles(&summary_, &failures_);
    for (auto& [track, ts] : summary_.tracks) {
      const int good = ts.frames - ts.failed_frames;
      ts.mean_reprojection_error = good > 0 ? reprojection_sum_[track] / good : kNaN;
    }
    outputs_.reset();
    summary_.total_seconds = total_timer_.Seconds();
  }

  void WriteSummary() {
    summary_reservation_.clear();  // WriteFileAtomically reuses its blocks
    const bool failed = failures_.any();
    nlohmann::json j;
    j["status"] = failed ? "failed" : summary_.interrupted ? "interrupted" : "complete";
    if (failed) {
      std::string error = failures_.messages[0];
      for (size_t i = 1; i < failures_.messages.size(); ++i) error += "; also " + failures_.messages[i];
      j["error"] = error;
    }
    if (!summary_.notes.empty()) j["notes"] = summary_.notes;
    if (!summary_.warnings.empty()) j["warnings"] = summary_.warnings;
    j["model"] = {{"path", model_path_}, {"id", summary_.model_id}};
    const KeypointFormat format = feed_->streaming() ? KeypointFormat::kOpenPose : feed_->sequence().format;
    j["options"] = {{"keypoints", options_.keypoints},
                    {"format", std::string(KeypointFormatName(format))},
                    {"layout", std::string(KeypointLayoutName(feed_->layout()))},
                    {"video", options_.video},
                    {"method", options_.method},
                    {"mapping", summary_.mapping_path.empty() ? std::string("none") : summary_.mapping_path},
                    {"min_confidence", options_.read.min_confidence},
                    {"warm_start", options_.warm_start},
                    {"frame", OutputFrameName(options_.world.frame)},
                    {"smoothing", options_.smoothing},
                    {"track_body", options_.track_body},
                    {"one_euro_min_cutoff", options_.one_euro.min_cutoff},
                    {"one_euro_beta", options_.one_euro.beta},
                    {"crf", options_.encoder.crf},
                    {"preset", options_.encoder.preset},
                    {"csv_layout", options_.csv_wide ? "wide" : "long"},
                    {"panel", OverlayPanelName(options_.overlay.panel)},
                    {"max_frames_in_flight", options_.max_frames_in_flight}};
    if (feed_->streaming()) {
      j["options"]["follow"] = options_.follow;
      j["options"]["idle_timeout_seconds"] = options_.stream.idle_timeout_seconds;
    }
    if (options_.encoder.fragmented) j["options"]["fragmented_mp4"] = true;
    if (!options_.write_bvh) j["options"]["bvh"] = false;
    if (options_.world.frame != OutputFrame::kView) {
      nlohmann::json c = {{"frame", OutputFrameName(options_.world.frame)},
                          {"units", "m"},
                          {"focal_px", intrinsics_.focal_px},
                          {"focal_from", focal_from_},
                          {"perspective", options_.world.perspective}};
      if (options_.world.frame == OutputFrame::kWorld) {
        c["ground"] = options_.world.ground;
        if (options_.world.ground) c["ground_poses"] = ground_.frames();
        if (world_) {
          c["camera_height_m"] = world_->camera_height_m();
          const Eigen::Vector3d up = world_->world_from_camera.row(1).transpose();
          c["up_in_camera"] = {up.x(), up.y(), up.z()};
        }
      }
      j["coordinates"] = c;
    }
    j["input"] = {{"keypoint_frames", summary_.keypoint_frames}, {"detections", summary_.detections},
                  {"tracked_in_file", !feed_->streaming() && feed_->sequence().tracked},
                  {"video_frames", summary_.video_frames},
                  {"frames_without_keypoints", summary_.frames_without_keypoints},
                  {"keypoint_frames_beyond_video", summary_.keypoint_frames_beyond_video},
                  {"confidences_clamped", summary_.confidences_clamped},
                  {"video_truncated", summary_.video_truncated},
                  {"keypoints_outside_frame", keypoints_outside_frame_},
                  {"width", width_}, {"height", height_},
                  {"rotation_degrees", reader_ ? reader_->info().rotation_degrees : 0},
                  {"fps", fps_}};
    if (const KeypointStream* stream = feed_->stream()) {
      const KeypointStreamStats& st = stream->stats();
      j["input"]["stream"] = {{"source", stream->source()},
                              {options_.follow ? "files" : "lines", st.lines},
                              {"skipped", st.skipped},
                              {"frames_backwards", st.frames_backwards},
                              {"skips", st.skips},
                              {"ended_mid_line", st.ended_mid_line},
                              {"ended_by", st.idle_timeout ? "idle_timeout"
                                           : st.sentinel   ? "sentinel"
                                           : st.folder_removed ? "folder_removed"
                                           : summary_.interrupted ? "interrupted"
                                                                  : "end_of_input"}};
    }
    if (reader_)
      j["input"]["video_ended_by"] = summary_.interrupted     ? "interrupted"
                                     : reader_->timed_out()   ? "idle_timeout"
                                     : summary_.video_truncated ? "truncated"
                                                                : "end_of_input";
    j["tracking"] = {{"tracks", summary_.tracking.tracks},           {"births", summary_.tracking.births},
                     {"deaths", summary_.tracking.deaths},           {"stitched", summary_.tracking.stitched},
                     {"dropped_tracks", summary_.tracking.dropped_tracks},
                     {"dropped_detections", summary_.tracking.dropped_detections}};
    if (feed_->streaming()) {
      j["tracking"]["mode"] = "online";
      j["tracking"]["stream_track_delay"] = options_.stream_track_delay;
      j["tracking"]["poor_detections"] = summary_.tracking.poor_detections;
      j["tracking"]["capped_detections"] = summary_.tracking.capped_detections;
      j["tracking"]["max_tracks"] = options_.stream_max_tracks;
      j["tracking"]["max_live_tracks"] = kMaxLiveTracks;
    }
    nlohmann::json tracks = nlohmann::json::object();
    for (const auto& [track, ts] : summary_.tracks)
      tracks[std::to_string(track)] = {{"frames", ts.frames}, {"failed_frames", ts.failed_frames},
                                       {"first_frame", ts.first_frame}, {"last_frame", ts.last_frame},
                                       {"mean_reprojection_error_px", std::isfinite(ts.mean_reprojection_error)
                                                                          ? nlohmann::json(ts.mean_reprojection_error)
                                                                          : nlohmann::json(nullptr)}};
    j["tracks"] = tracks;
    j["timing"] = {{"total_seconds", summary_.total_seconds}, {"read_seconds", summary_.read_seconds},
                   {"reconstruct_cpu_seconds", summary_.reconstruct_seconds}, {"frames", summary_.frames},
                   {"frames_per_second", summary_.frames / std::max(summary_.total_seconds, 1e-9)}};
    j["outputs"] = summary_.outputs;
    j["fingerprint"] = VideoFingerprint(options_, input_fingerprints_);  // what plcr batch compares to resume
    try {
      ClearNegativeZeros(&j);
      WriteFileAtomically((fs::path(options_.out_dir) / "summary.json").string(), j.dump(2) + "\n");
      summary_.outputs.push_back("summary.json");
    } catch (const std::exception& e) {
      failures_.Remember(e);
    }
  }

  const VideoOptions& options_;
  const VideoProgress& progress_;
  std::string summary_reservation_;  // summary.json's reserved temporary until WriteSummary
  Timer total_timer_, run_timer_;
  VideoSummary summary_;
  Failures failures_;
  std::unique_ptr<FolderLock> lock_;
  // Inputs.
  std::string model_path_;
  nlohmann::json input_fingerprints_;  // taken before the inputs were read
  std::unique_ptr<ReconstructionModel> model_;
  ReconstructOptions reconstruct_options_;
  std::unique_ptr<KeypointFeed> feed_;
  TrackingSummary offline_tracking_;
  bool mapping_resolved_ = false;
  std::unique_ptr<VideoReader> reader_;
  bool video_has_rate_ = false;  // the video says its frame rate: its frames' own timestamps are used
  int width_ = 0, height_ = 0;
  double fps_ = 25;
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  BvhWriteOptions bvh_options_;
  bool keypoints_outside_frame_ = false;
  // Frame order: the video's frames, or the keypoints' frame indices from the first to the last.
  int first_frame_ = 0, last_frame_ = -1, total_ = 0;
  // Outputs.
  std::unique_ptr<OverlayRenderer> renderer_;
  std::unique_ptr<VideoOutputs> outputs_;
  // Graph state: the source's counters, the tracks' states, the writer's sums.
  int next_frame_ = 0, job_count_ = 0, last_written_frame_ = -1;
  std::map<int, TrackState> states_;
  std::mutex states_mutex_;     // states_ between the source (inserts) and the writer (erases)
  std::vector<int> retiring_;   // finished tracks waiting for the world frame's pending rows
  // --frame world / camera.
  PinholeIntrinsics intrinsics_;
  std::string focal_from_;  // where intrinsics_.focal_px came from (summary.json "coordinates")
  const WorldFrame level_camera_ = LevelCameraFrame();  // --frame camera's BVH: y up
  GroundEstimator ground_;
  std::optional<WorldFrame> world_;
  struct PendingRows {
    int frame;
    double time_s;
    TrackResult result;
  };
  std::vector<PendingRows> pending_;
  std::map<int, double> reprojection_sum_;
  std::string rows_;
  // Finished jobs go back to a pool, so the frame buffers are reused instead
  // of allocated (and zeroed) for every frame.
  std::vector<JobPtr> pool_;
  std::mutex pool_mutex_;
};

}  // namespace

VideoSummary RunVideoPipeline(const VideoOptions& options, const VideoProgress& progress) {
  return VideoRun(options, progress).Run();
}

}  // namespace plcr
