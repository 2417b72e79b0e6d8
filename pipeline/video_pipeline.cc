#include "pipeline/video_pipeline.h"

#include "io/bvh_writer.h"
#include "io/camera_metadata.h"
#include "io/keypoint_stream.h"
#include "io/mapping_file.h"
#include "io/model_file.h"
#include "pipeline/fingerprint.h"
#include "pipeline/keypoint_feed.h"
#include "pipeline/video_frame.h"
#include "pipeline/video_outputs.h"
#include "pipeline/video_report.h"
#include "pipeline/video_stages.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"
#include "util/option_names.h"
#include "util/stats.h"
#include "util/text.h"
#include "util/timer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <tuple>
#include <unistd.h>
#include <utility>

namespace plcr {

namespace {

namespace fs = std::filesystem;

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

}  // namespace

void RequestVideoStop() { g_process_stop_flag->store(true, std::memory_order_relaxed); }
bool VideoStopRequested() { return g_process_stop.cancelled(); }
CancelToken ProcessVideoStopToken() { return g_process_stop; }

namespace {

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
    if (failures_.any()) failures_.Throw();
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
    OpenVideo();  // first: its picture's size is the one normalized keypoints (MediaPipe, YOLO) are fractions of
    OpenKeypoints();
    summary_.read_seconds = read_timer.Seconds();
    ResolvePicture();
    ResolveCamera();
    settings_.world = options_.world;
    settings_.warm_start = options_.warm_start;
    settings_.track_body = options_.track_body;
    settings_.smoothing = options_.smoothing;
    const KeypointSequence& sequence = feed_->sequence();
    if (!sequence.frames.empty()) {
      first_frame_ = reader_ ? 0 : sequence.frames.front().frame;
      last_frame_ = sequence.frames.back().frame;
    }
    total_ = reader_ && reader_->info().frame_count > 0 ? static_cast<int>(reader_->info().frame_count)
             : streaming()                              ? 0
                                                        : last_frame_ - first_frame_ + 1;
  }

  // The keypoints: a stream opened (tracked online as it is read), or a file
  // read whole, its mapping resolved and its tracks made.
  void OpenKeypoints() {
    if (streaming()) {
      // Without --video a frame beyond the span from the first is skipped (counted), not fatal.
      KeypointStreamOptions stream_options = options_.stream;
      if (options_.video.empty()) stream_options.max_frame_span = kMaxFrameSpan;
      std::unique_ptr<KeypointStream> stream =
          options_.follow
              ? FollowOpenPoseFolder(options_.keypoints, options_.read, stream_options, options_.cancel)
              : OpenKeypointLineStream(STDIN_FILENO, "<stdin>", options_.read, stream_options, options_.cancel);
      feed_ = std::make_unique<KeypointFeed>(std::move(stream), options_.tracking, options_.stream_track_delay,
                                             reconstruct_options_.min_observed_joints, options_.stream_max_tracks);
    } else {
      KeypointReadOptions read = options_.read;
      if (read.image_width == 0 && reader_) {
        read.image_width = reader_->info().width;
        read.image_height = reader_->info().height;
      }
      KeypointSequence sequence = ReadKeypoints(options_.keypoints, options_.format, read);
      if (sequence.clamps.count > 0)
        summary_.warnings.push_back(
            PrintableText(fmt::format("{}: {}", options_.keypoints, sequence.clamps.Warning())));
      summary_.confidences_clamped = sequence.clamps.count;
      reconstruct_options_.keypoint_offsets = ResolveKeypointMapping(
          options_.mapping, std::string(KeypointLayoutName(sequence.layout)), &summary_.mapping_path);
      offline_tracking_ = AssignTracks(&sequence, options_.tracking);
      CleanTracks(&sequence, options_.tracking, &offline_tracking_);
      feed_ = std::make_unique<KeypointFeed>(std::move(sequence));
    }
  }

  // The video, if any. --threads N: N for the decoder too (0: libavcodec's automatic).
  // A pipe or URL that stalls ends after --idle-timeout; a signal stops every read.
  void OpenVideo() {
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
  }

  // The picture's size and rate: the video's, --canvas or the keypoints'
  // extent; --fps, the video's or 25.
  void ResolvePicture() {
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
      throw InputError(options_.video, fmt::format("a frame rate of {} fps is out of range (1/3600 to 1000): give {}",
                                                   fps_, OptionName("video.fps")));
    summary_.width = width_;
    summary_.height = height_;
    summary_.fps = fps_;
    settings_.image_centre = Eigen::Vector2d(width_ / 2.0, height_ / 2.0);
  }

  // The world and camera frames: the focal length from world.focal_px, the
  // video's metadata (a 35 mm-equivalent focal length) or world.fov_deg.
  void ResolveCamera() {
    WorldOptions world = options_.world;
    std::string& focal_from = summary_.coordinates.focal_from;
    focal_from = world.focal_px > 0 ? OptionName("world.focal_px")
                                    : fmt::format("{} {:g}", OptionName("world.fov_deg"), world.fov_deg);
    if (world.focal_px <= 0 && world.focal_from_metadata && reader_) {
      std::error_code ec;
      // A regular file only: opening a named pipe would block (and take its bytes).
      if (fs::is_regular_file(options_.video, ec)) {
        const std::vector<CameraMetadataItem> metadata = ReadCameraMetadata(options_.video);
        if (const std::optional<Focal35mm> f = FindFocalLength35mm(metadata)) {
          world.focal_35mm_mm = f->millimetres;
          focal_from = fmt::format("the video's metadata: {} = {:g} mm (35 mm equivalent)", f->key, f->millimetres);
        } else if (const std::optional<CameraMetadataItem> bad = FindInvalidFocalLength35mm(metadata)) {
          summary_.warnings.push_back(PrintableText(fmt::format(
              "{}: the metadata's {} = '{}' is not a 35 mm-equivalent focal length ({:g} to {:g} mm): ignored, the "
              "focal length is from {}",
              options_.video, bad->key, bad->value, kMinFocalLength35mm, kMaxFocalLength35mm, focal_from)));
        }
      }
    }
    settings_.intrinsics = IntrinsicsFor(world, width_, height_);
    summary_.coordinates.focal_px = settings_.intrinsics.focal_px;
  }

  void CheckFrameSpan(int first, int last) const {
    const int64_t span = int64_t{last} - first + 1;
    if (span > kMaxFrameSpan)
      throw InputError(
          options_.keypoints,
          fmt::format("the keypoint frames {} to {} span {} frames, more than the {} a clip may span "
                      "without {} ({:.1f} h at {:g} fps): give the video, or split the keypoints",
                      first, last, span, kMaxFrameSpan, OptionName("video.video"), kMaxFrameSpan / fps_ / 3600, fps_));
  }

  // The folder (locked, the outputs of an earlier run removed), temporary
  // names unique to this process, renamed at the end.
  void OpenOutputs() {
    CreateOutputFolder(options_.out_dir);
    if (!lock_) lock_ = std::make_unique<FolderLock>(options_.out_dir);
    const fs::path out(options_.out_dir);
    RemoveEarlierOutputs(out);
    renderer_ = std::make_unique<OverlayRenderer>(width_, height_, options_.overlay);
    outputs_ = std::make_unique<VideoOutputs>(out, options_, fps_, *renderer_,
                                              model_->model().skeleton.mean_bone_length(), bvh_options_, live());
    if (options_.report.write) {
      report_ = std::make_unique<ReportRecorder>(options_.world.frame, options_.report.max_plot_points);
      outputs_->RecordReport(report_.get());
    }
    reconstruct_ = std::make_unique<ReconstructStage>(*model_, reconstruct_options_, settings_);
    smooth_ = std::make_unique<SmoothStage>(model_->model().skeleton.mean_bone_length(), settings_);
    render_ = std::make_unique<RenderStage>(*renderer_, settings_);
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
      job->states.push_back(&states_.try_emplace(d.track, options_.one_euro).first->second);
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

  // Write (serial, in frame order): video frame, CSV rows, BVH frames, the
  // counts; the frame's buffers back to the pool.
  tbb::flow::continue_msg WriteFrame(JobPtr job) {
    if (outputs_->has_video()) outputs_->WriteVideoFrame(job->rendered, video_has_rate_ ? &job->time_s : nullptr);
    outputs_->WriteCoordinates(*job);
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
      if (!r.ok)
        ++ts.failed_frames;
      else
        reprojection_sum_[r.track] += r.reprojection_error;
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
    if (outputs_->has_pending() || retiring_.empty()) return;
    std::vector<int> ids = std::move(retiring_);
    retiring_.clear();
    {
      std::lock_guard<std::mutex> lock(states_mutex_);
      for (const int id : ids) states_.erase(id);
    }
    for (const int id : ids) outputs_->CloseTrackBvh(id, &summary_);
  }

  // The flow graph, in a task arena of --threads slots:
  //   source -> limiter -> reconstruct -> sequencer -> smooth -> render -> sequencer -> write.
  // A failure in any stage (a corrupt video frame, a full disk) cancels the
  // graph; the outputs are still closed up to the last frame written.
  void Process() {
    int threads =
        options_.threads > 0 ? options_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    // A stream's source waits for the next frame in one slot: one more for the work.
    if (streaming()) threads = std::max(threads, 2);
    summary_.threads = threads;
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
    tbb::flow::function_node<JobPtr, JobPtr> reconstruct(
        g, reconstruct_concurrency, [this](JobPtr job) { return (*reconstruct_)(std::move(job)); });
    auto by_ordinal = [](const JobPtr& job) { return static_cast<size_t>(job->ordinal); };
    tbb::flow::sequencer_node<JobPtr> reorder(g, by_ordinal);  // back in frame order for the smoothing
    tbb::flow::function_node<JobPtr, JobPtr> smooth(g, tbb::flow::serial,
                                                    [this](JobPtr job) { return (*smooth_)(std::move(job)); });
    tbb::flow::function_node<JobPtr, JobPtr> render(g, tbb::flow::unlimited, [this](JobPtr job) {
      return outputs_->has_video() ? (*render_)(std::move(job)) : job;
    });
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
    if (outputs_->has_pending()) {
      try {
        outputs_->FlushPendingCoordinates(smooth_->placement().Final());
      } catch (const std::exception& e) {
        failures_.Remember(e);
      }
    }
    outputs_->CloseVideoAndCsv(&summary_, &failures_);
    const bool failed = failures_.any();
    const Eigen::AlignedBox2d& extent = feed_->extent();
    summary_.keypoints_outside_frame =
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
        summary_.warnings.push_back(fmt::format(
            "{}: {} (from frame {}) {} beyond the video's last "
            "frame ({}): ignored",
            options_.keypoints, Plural(summary_.keypoint_frames_beyond_video, "keypoint frame"), first_beyond,
            summary_.keypoint_frames_beyond_video == 1 ? "is" : "are", summary_.video_frames - 1));
      for (const std::string& w : reader_->warnings()) summary_.warnings.push_back(w);
    }
    if (reader_ && reader_->timed_out())
      summary_.warnings.push_back(fmt::format(
          "{}: no video data for {:g} s ({}): the video was ended there ({} frames)", options_.video,
          options_.stream.idle_timeout_seconds, OptionName("stream.idle_timeout_seconds"), summary_.video_frames));
    if (reader_ && summary_.keypoints_outside_frame)
      summary_.warnings.push_back(fmt::format(
          "{}: the keypoints reach from ({:.0f}, {:.0f}) to ({:.0f}, {:.0f}) px, outside "
          "the {}x{} video: are they from a video of another size?",
          options_.keypoints, extent.min().x(), extent.min().y(), extent.max().x(), extent.max().y(), width_, height_));
    WarnOfInputsChangedDuringTheRun();
    if (const KeypointStream* stream = feed_->stream()) {
      const KeypointStreamStats& st = stream->stats();
      if (st.skipped > 0)
        summary_.warnings.push_back(fmt::format("{}: {} of {} {} skipped (first: {})", stream->source(), st.skipped,
                                                st.lines, options_.follow ? "files" : "lines", st.skips.front()));
      if (st.idle_timeout)
        summary_.warnings.push_back(fmt::format("{}: no new keypoints for {:g} s ({}): the stream was ended there",
                                                stream->source(), options_.stream.idle_timeout_seconds,
                                                OptionName("stream.idle_timeout_seconds")));
      if (st.folder_removed)
        summary_.warnings.push_back(
            fmt::format("{}: the followed folder was removed: the stream was ended there", stream->source()));
      const TrackingSummary tracking = feed_->tracking(offline_tracking_);
      if (tracking.poor_detections > 0)
        summary_.warnings.push_back(
            fmt::format("{}: {} detections with fewer than {} observed joints (too few to "
                        "reconstruct) dropped",
                        stream->source(), tracking.poor_detections, reconstruct_options_.min_observed_joints));
      if (tracking.capped_detections > 0)
        summary_.warnings.push_back(
            fmt::format("{}: {} detections dropped: a new track would have been more than "
                        "{} {} in all or {} at once",
                        stream->source(), tracking.capped_detections, OptionName("video.stream_max_tracks"),
                        options_.stream_max_tracks, kMaxLiveTracks));
      const std::string stitching =
          options_.tracking.stitch_max_gap > 0
              ? fmt::format("a new detection continues a track last seen at most {} {} frames before",
                            OptionName("tracking.stitch_max_gap"), options_.tracking.stitch_max_gap)
              : std::string("no stitching");
      summary_.notes.push_back(options_.stream_track_delay > 0
                                   ? fmt::format("tracking online (a stream): {}; {} within {} {} frames", stitching,
                                                 OptionName("tracking.min_track_frames"),
                                                 OptionName("video.stream_track_delay"), options_.stream_track_delay)
                                   : fmt::format("tracking online (a stream): {}; no {}", stitching,
                                                 OptionName("tracking.min_track_frames")));
    }
    summary_.keypoint_frames = feed_->frames_read();
    summary_.detections = feed_->detections();
    summary_.tracking = feed_->tracking(offline_tracking_);
    outputs_->CloseBvhFiles(&summary_, &failures_);
    for (auto& [track, ts] : summary_.tracks) {
      const int good = ts.frames - ts.failed_frames;
      ts.mean_reprojection_error =
          good > 0 ? reprojection_sum_[track] / good : std::numeric_limits<double>::quiet_NaN();
    }
    outputs_.reset();
    summary_.total_seconds = total_timer_.Seconds();
  }

  // The values the run used, then summary.json (VideoSummary::ToJson).
  void WriteSummary() {
    summary_reservation_.clear();  // WriteFileAtomically reuses its blocks
    summary_.error = failures_.Message();
    summary_.model_path = model_path_;
    summary_.streaming = feed_->streaming();
    summary_.format = feed_->streaming() ? KeypointFormat::kOpenPose : feed_->sequence().format;
    summary_.layout = feed_->layout();
    summary_.tracked_in_file = !feed_->streaming() && feed_->sequence().tracked;
    if (reader_) summary_.rotation_degrees = reader_->info().rotation_degrees;
    if (const KeypointStream* stream = feed_->stream()) {
      const KeypointStreamStats& st = stream->stats();
      summary_.stream = StreamSummary{stream->source(), st,
                                      st.idle_timeout        ? "idle_timeout"
                                      : st.sentinel          ? "sentinel"
                                      : st.folder_removed    ? "folder_removed"
                                      : summary_.interrupted ? "interrupted"
                                                             : "end_of_input"};
    }
    if (reader_)
      summary_.video_ended_by = summary_.interrupted       ? "interrupted"
                                : reader_->timed_out()     ? "idle_timeout"
                                : summary_.video_truncated ? "truncated"
                                                           : "end_of_input";
    const WorldPlacement& placement = smooth_->placement();
    summary_.coordinates.ground_poses = placement.ground_poses();
    if (placement.world()) {
      summary_.coordinates.camera_height_m = placement.world()->camera_height_m();
      summary_.coordinates.up_in_camera = placement.world()->world_from_camera.row(1).transpose();
    }
    summary_.fingerprint = VideoFingerprint(options_, input_fingerprints_);
    WriteReportPage();
    summary_.error = failures_.Message();  // with the report's error, if any
    try {
      WriteFileAtomically((fs::path(options_.out_dir) / "summary.json").string(),
                          summary_.ToJson(options_).dump(2) + "\n");
      summary_.outputs.push_back("summary.json");
    } catch (const std::exception& e) {
      failures_.Remember(e);
    }
  }

  // report.html (--report): the summary as it stands (without report.html in its outputs), the frames recorded.
  void WriteReportPage() {
    if (!report_) return;
    ReportHeadline headline;
    headline.keypoints = options_.keypoints;
    headline.video = options_.video;
    headline.out_dir = options_.out_dir;
    headline.has_overlay =
        std::find(summary_.outputs.begin(), summary_.outputs.end(), "overlay.mp4") != summary_.outputs.end();
    headline.summary = summary_.ToJson(options_);
    try {
      WriteReport((fs::path(options_.out_dir) / "report.html").string(), report_->ToJson(headline));
      summary_.outputs.push_back("report.html");
    } catch (const std::exception& e) {
      failures_.Remember(e);
    }
    report_.reset();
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
  BvhWriteOptions bvh_options_;
  // Frame order: the video's frames, or the keypoints' frame indices from the first to the last.
  int first_frame_ = 0, last_frame_ = -1, total_ = 0;
  // Outputs.
  std::unique_ptr<OverlayRenderer> renderer_;
  std::unique_ptr<VideoOutputs> outputs_;
  std::unique_ptr<ReportRecorder> report_;  // --report: the frames for report.html
  // The stages (made once the inputs are known; they read settings_).
  FrameStageSettings settings_;
  std::unique_ptr<ReconstructStage> reconstruct_;
  std::unique_ptr<SmoothStage> smooth_;
  std::unique_ptr<RenderStage> render_;
  // Graph state: the source's counters, the tracks' states, the writer's sums.
  int next_frame_ = 0, job_count_ = 0, last_written_frame_ = -1;
  std::map<int, TrackState> states_;
  std::mutex states_mutex_;    // states_ between the source (inserts) and the writer (erases)
  std::vector<int> retiring_;  // finished tracks waiting for the world frame's pending rows
  std::map<int, double> reprojection_sum_;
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
