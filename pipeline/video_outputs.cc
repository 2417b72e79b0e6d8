#include "pipeline/video_outputs.h"

#include "reconstruct/camera_space.h"
#include "util/option_names.h"
#include "util/error.h"
#include "util/text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace plcr {

namespace fs = std::filesystem;

namespace {

// A value that rounds to zero is 0.0000, never -0.0000.
std::string CsvNumber(double v) { return std::isfinite(v) ? FormatFixed(v, 4) : "nan"; }

}  // namespace

bool IsVideoOutputName(const std::string& name) {
  if (name == "overlay.mp4" || name == "trajectories.csv" || name == "summary.json" || name == "report.html")
    return true;
  const std::string prefix = "track_";
  const std::string suffix = name.size() > 4 ? name.substr(name.size() - 4) : "";
  if ((suffix != ".bvh" && suffix != ".trc" && suffix != ".glb") || name.size() <= prefix.size() + suffix.size() ||
      name.rfind(prefix, 0) != 0)
    return false;
  const std::string id = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  const size_t digits = id[0] == '-' ? 1 : 0;
  return id.size() > digits && id.find_first_not_of("0123456789", digits) == std::string::npos;
}

bool IsVideoOutputOrTemporary(const std::string& name) {
  if (IsVideoOutputName(name)) return true;
  for (const std::string ending : {".mp4", ".csv", ".json", ".html", ".bvh", ".trc", ".glb"}) {
    const size_t at = name.find(ending + ".");
    if (at != std::string::npos) {
      const std::string output = name.substr(0, at + ending.size());
      if (IsVideoOutputName(output) && IsTemporaryOf(name, output)) return true;
    }
  }
  return false;
}

void CheckInputsAreNotOutputs(const VideoOptions& options) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(options.out_dir), ec);
  if (ec) return;
  for (const auto& [option, path] :
       {std::pair<std::string, std::string>{OptionName("video.keypoints"), options.keypoints},
        {OptionName("video.video"), options.video}}) {
    if (path.empty()) continue;
    const fs::path input = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec || input.parent_path() != out || !IsVideoOutputOrTemporary(input.filename().string())) continue;
    throw OptionError(option, fmt::format("{} is {}, an output plcr video writes into {} {}: it would be "
                                          "overwritten; write into another folder or move the input",
                                          path, input.string(), OptionName("video.out_dir"), options.out_dir));
  }
}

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

void Failures::Remember(const std::exception& e) {
  errors.push_back(std::current_exception());
  messages.push_back(e.what());
}

std::string Failures::Message() const {
  std::string message;
  for (size_t i = 0; i < messages.size(); ++i) message += (i == 0 ? "" : "; also ") + messages[i];
  return message;
}

void Failures::Throw() const {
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

std::string TrajectoryCsvHeader(bool wide, OutputFrame frame) {
  // The view frame's columns are in cm (x, y, z), the world's and camera's in metres (x_m, y_m, z_m).
  const char* unit = frame == OutputFrame::kView ? "" : "_m";
  if (!wide) return fmt::format("frame,time_s,track,joint,x{0},y{0},z{0},confidence,reprojection_error\n", unit);
  std::string h = "frame,time_s,track,status,reprojection_error";
  for (int l = 0; l < kNumJoints; ++l)
    h += fmt::format(",{0}_x{1},{0}_y{1},{0}_z{1},{0}_confidence", JointName(l), unit);
  return h + "\n";
}

void AppendTrajectoryCsvRows(bool wide, int frame, double t, const TrackResult& r, const JointPositions& joints,
                             std::string* rows) {
  if (wide) {
    *rows += fmt::format("{},{:.4f},{},{},{}", frame, t, r.track, r.status, CsvNumber(r.reprojection_error));
    for (int l = 0; l < kNumJoints; ++l)
      *rows += fmt::format(",{},{},{},{:.3f}", CsvNumber(joints(0, l)), CsvNumber(joints(1, l)),
                           CsvNumber(joints(2, l)), r.observed.weights[l]);
    *rows += "\n";
    return;
  }
  for (int l = 0; l < kNumJoints; ++l)
    *rows += fmt::format("{},{:.4f},{},{},{},{},{},{:.3f},{}\n", frame, t, r.track, JointName(l),
                         CsvNumber(joints(0, l)), CsvNumber(joints(1, l)), CsvNumber(joints(2, l)),
                         r.observed.weights[l], CsvNumber(r.reprojection_error));
}

VideoOutputs::VideoOutputs(const fs::path& out, const VideoOptions& options, double fps,
                           const OverlayRenderer& renderer, const std::array<double, kNumBones>& bone_lengths,
                           const BvhWriteOptions& bvh_options, bool live)
    : out_(out),
      frame_(options.world.frame),
      csv_wide_(options.csv_wide),
      csv_(std::make_unique<AtomicFileWriter>((out / "trajectories.csv").string())),
      live_(live),
      bone_lengths_(bone_lengths),
      bvh_options_(bvh_options) {
  if (live_) csv_->KeepFlushedOnFailure();
  csv_->Write(TrajectoryCsvHeader(options.csv_wide, options.world.frame));
  csv_->Flush();
  write_bvh_ = options.write_bvh;
  write_trc_ = options.write_trc;
  write_glb_ = options.write_glb;
  if (options.write_video) {
    EncoderOptions encoder = options.encoder;
    encoder.threads = options.threads;  // --threads N: N for x264 too (0: its own choice)
    video_ = VideoWriter::Open((out / "overlay.mp4").string(), renderer.output_width(), renderer.output_height(), fps,
                               encoder);
  }
}

VideoOutputs::~VideoOutputs() {
  if (video_ && !closed_) video_->Discard();
}
void VideoOutputs::WriteVideoFrame(const Image& rendered, const double* time_s) {
  try {
    if (time_s)
      video_->Write(rendered, *time_s);
    else
      video_->Write(rendered);
  } catch (...) {
    video_failed_ = true;
    throw;
  }
}

void VideoOutputs::WriteCsvRows(const std::string& rows) {
  try {
    csv_->Write(rows);
    csv_->Flush();
    if (!rows.empty()) ++csv_frames_;
  } catch (...) {
    csv_failed_ = true;
    throw;
  }
}

void VideoOutputs::AddBvhFrame(int track, int frame, const JointPositions& joints) {
  if ((!write_bvh_ && !write_trc_ && !write_glb_) || failed_tracks_.count(track)) return;
  try {
    auto it = tracks_.find(track);
    if (it == tracks_.end()) {
      TrackFiles files;
      files.first_frame = frame;
      if (write_bvh_)
        files.bvh = std::make_unique<BvhStreamWriter>((out_ / fmt::format("track_{}.bvh", track)).string(),
                                                      bone_lengths_, bvh_options_);
      if (write_trc_)
        files.trc = std::make_unique<TrcStreamWriter>((out_ / fmt::format("track_{}.trc", track)).string(),
                                                      TrcWriteOptions{1.0 / bvh_options_.frame_time});
      if (write_glb_)
        files.glb = std::make_unique<GltfStreamWriter>(
            (out_ / fmt::format("track_{}.glb", track)).string(), bone_lengths_,
            GltfWriteOptions{bvh_options_.frame_time, fmt::format("track_{}", track)});
      it = tracks_.emplace(track, std::move(files)).first;
    }
    if (it->second.bvh) it->second.bvh->Add(frame - it->second.first_frame, joints);
    if (it->second.trc) it->second.trc->Add(frame - it->second.first_frame, joints);
    if (it->second.glb) it->second.glb->Add(frame - it->second.first_frame, joints);
    if (joints.allFinite()) it->second.reconstructed = true;
  } catch (...) {
    failed_tracks_.insert(track);
    tracks_.erase(track);
    throw;
  }
}

// A track's files closed, their names to summary->outputs; none when no
// frame was reconstructed (a rest pose only would claim a motion: the
// writers are destroyed, nothing is left).
void VideoOutputs::CloseTrackFiles(int track, TrackFiles* files, VideoSummary* summary) {
  if (!files->reconstructed) {
    auto note = [&](const char* ext) {
      summary->notes.push_back(
          fmt::format("track {}: no frame could be reconstructed, so no track_{}.{}", track, track, ext));
    };
    if (files->bvh) note("bvh");
    if (files->trc) note("trc");
    if (files->glb) note("glb");
    return;
  }
  if (files->bvh) {
    files->bvh->Close();
    summary->outputs.push_back(fmt::format("track_{}.bvh", track));
  }
  if (files->trc) {
    files->trc->Close();
    summary->outputs.push_back(fmt::format("track_{}.trc", track));
  }
  if (files->glb) {
    files->glb->Close();
    summary->outputs.push_back(fmt::format("track_{}.glb", track));
  }
}

void VideoOutputs::CloseTrackBvh(int track, VideoSummary* summary) {
  const auto it = tracks_.find(track);
  if (it == tracks_.end()) return;
  TrackFiles files = std::move(it->second);
  tracks_.erase(it);
  CloseTrackFiles(track, &files, summary);
}

void VideoOutputs::CloseVideoAndCsv(VideoSummary* summary, Failures* failures) {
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
      summary->notes.push_back(
          fmt::format("trajectories.csv kept up to the write that failed ({} bytes, {} frames' "
                      "rows, each frame whole)",
                      bytes, csv_frames_));
    } catch (const std::exception& e) {
      failures->Remember(e);
    }
  }
  csv_.reset();  // a failed one's temporary file is removed (AtomicFileWriter)
}

void VideoOutputs::CloseBvhFiles(VideoSummary* summary, Failures* failures) {
  for (auto& [track, files] : tracks_) {
    try {
      CloseTrackFiles(track, &files, summary);
    } catch (const std::exception& e) {
      failures->Remember(e);
    }
  }
  tracks_.clear();
  if (!write_bvh_)
    summary->notes.push_back("no track_<id>.bvh (" + OptionName("video.no_bvh") + ", or " + OptionName("video.export") +
                             " without bvh)");
}

void VideoOutputs::WriteCoordinates(const FrameJob& job) {
  if (report_) report_->AddFrame(job.frame, job.time_s);
  rows_.clear();
  for (const TrackResult& r : job.results) AddTrack(job.frame, job.time_s, r, job.world);
  WriteCsvRows(rows_);
}

void VideoOutputs::FlushPendingCoordinates(const WorldFrame& world) {
  rows_.clear();
  AddPendingInWorld(world);
  WriteCsvRows(rows_);
}

// The rows kept while the floor was not known, in the world frame now (to rows_).
void VideoOutputs::AddPendingInWorld(const WorldFrame& world) {
  std::vector<PendingRows> pending = std::move(pending_);
  pending_.clear();
  for (const PendingRows& p : pending) AddInWorld(p.frame, p.time_s, p.result, world);
}

// A track's CSV rows (to rows_) and BVH frame in the output frame.
void VideoOutputs::AddTrack(int frame, double t, const TrackResult& r, const std::optional<WorldFrame>& world) {
  switch (frame_) {
    case OutputFrame::kView: AddRows(frame, t, r, r.joints_in_view, r.joints_in_view); return;
    case OutputFrame::kCamera:
      // The BVH is y up: the camera frame turned so (cm).
      AddRows(frame, t, r, r.joints_in_camera, level_camera_.ToWorld(r.joints_in_camera) / kMetresPerModelUnit);
      return;
    case OutputFrame::kWorld:
      if (!world) {
        pending_.push_back({frame, t, r});
        return;
      }
      AddPendingInWorld(*world);
      AddInWorld(frame, t, r, *world);
      return;
  }
}

void VideoOutputs::AddInWorld(int frame, double t, const TrackResult& r, const WorldFrame& world) {
  const JointPositions in_world = world.ToWorld(r.joints_in_camera);
  AddRows(frame, t, r, in_world, in_world / kMetresPerModelUnit);
}

void VideoOutputs::AddRows(int frame, double t, const TrackResult& r, const JointPositions& joints_out,
                           const JointPositions& joints_bvh) {
  AppendTrajectoryCsvRows(csv_wide_, frame, t, r, joints_out, &rows_);
  AddBvhFrame(r.track, frame, joints_bvh);
  if (report_) report_->AddTrackFrame(r.track, frame, joints_out, r.reprojection_error, r.observed.weights.mean());
}

}  // namespace plcr
