// The outputs sink of plcr video: the files it writes into --out
// (overlay.mp4, trajectories.csv, track_<id>.bvh, .trc, .glb) under temporary names,
// renamed into place when closed; the CSV's rows and the BVH frames of each
// frame in the output frame (--frame world, camera or view); the names that
// are plcr video's outputs in a folder.
#pragma once

#include "io/bvh_writer.h"
#include "io/gltf_writer.h"
#include "io/trc_writer.h"
#include "pipeline/video_frame.h"
#include "pipeline/video_options.h"
#include "pipeline/video_report.h"
#include "pipeline/video_summary.h"
#include "util/file.h"
#include "video/render.h"
#include "video/video_io.h"

#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace plcr {

// What plcr video writes into --out: overlay.mp4, trajectories.csv,
// summary.json, report.html and track_<id>.bvh, .trc and .glb.
bool IsVideoOutputName(const std::string& name);
// An output, or the temporary file of one (output.part, .part-<pid>, .tmp-<pid>).
bool IsVideoOutputOrTemporary(const std::string& name);
// Refuses (OptionError naming --keypoints or --video) an input that
// is (or, through "." or a symbolic link, resolves to) one of the outputs in
// options.out_dir: it would be overwritten or removed.
void CheckInputsAreNotOutputs(const VideoOptions& options);
// The outputs of an earlier run in the folder (and the temporaries of a run
// that was killed): removed, so that the folder holds this run's outputs
// only. Nothing else is touched. Throws OutputError naming what it cannot remove.
void RemoveEarlierOutputs(const std::filesystem::path& out);

// Every error of a run, the first (it stopped the run) first.
struct Failures {
  std::vector<std::exception_ptr> errors;
  std::vector<std::string> messages;
  // Call inside the catch block of e.
  void Remember(const std::exception& e);
  bool any() const { return !errors.empty(); }
  // "first; also second; also ..." ("" when none).
  std::string Message() const;
  // The first error with the others appended, as the same kind of error (so
  // the exit code is the first's). Only when any().
  [[noreturn]] void Throw() const;
};

// trajectories.csv's header line: long (a row per joint) or wide (a row per
// frame and track); metres (_m) but in the view frame (cm).
std::string TrajectoryCsvHeader(bool wide, OutputFrame frame);
// A track's rows of one frame in that layout, appended to rows.
void AppendTrajectoryCsvRows(bool wide, int frame, double time_s, const TrackResult& r, const JointPositions& joints,
                             std::string* rows);

// The files of a run in --out, written under temporary names and renamed
// into place by the Close* calls; destroyed before them (an exception),
// nothing complete-looking is left: the temporaries are removed.
class VideoOutputs {
 public:
  // live: a run on a live source (a keypoint stream, a video pipe): a CSV
  // write that fails keeps the rows written before it (see CloseVideoAndCsv).
  // The overlay is renderer's size at fps; the BVHs have these bones.
  VideoOutputs(const std::filesystem::path& out, const VideoOptions& options, double fps,
               const OverlayRenderer& renderer, const std::array<double, kNumBones>& bone_lengths,
               const BvhWriteOptions& bvh_options, bool live);
  ~VideoOutputs();
  VideoOutputs(const VideoOutputs&) = delete;
  VideoOutputs& operator=(const VideoOutputs&) = delete;

  bool has_video() const { return video_ != nullptr; }
  // report.html's data: every frame written and each track's joints in the
  // output frame go to recorder too (nullptr: none). Set before the first frame.
  void RecordReport(ReportRecorder* recorder) { report_ = recorder; }
  // The overlay frame, at time_s (the video's own timing) or at the next 1/fps.
  void WriteVideoFrame(const Image& rendered, const double* time_s);
  // The job's tracks in the output frame: CSV rows (flushed: a reader of the
  // temporary file sees them at once) and BVH frames. --frame world before
  // the floor is known (job.world empty): kept, without the images, until a
  // frame with the floor comes or FlushPendingCoordinates.
  void WriteCoordinates(const FrameJob& job);
  // Rows are waiting for the world frame.
  bool has_pending() const { return !pending_.empty(); }
  // The waiting rows in this world frame (the floor from fewer poses than
  // --ground-frames, at the end).
  void FlushPendingCoordinates(const WorldFrame& world);
  // A finished track's BVH (and TRC, glTF), closed now (a stream: its buffer and temporary
  // are not kept to the end). Throws OutputError naming it.
  void CloseTrackBvh(int track, VideoSummary* summary);
  // The overlay and the CSV renamed into place (a failed one's temporary
  // removed first: on a full disk that makes room for the others). A live
  // run's CSV whose write failed is kept, complete up to the last frame
  // whose rows were all flushed: those rows came from a source that cannot
  // be read again. Errors go to failures; written files to summary->outputs.
  void CloseVideoAndCsv(VideoSummary* summary, Failures* failures);
  void CloseBvhFiles(VideoSummary* summary, Failures* failures);

 private:
  void WriteCsvRows(const std::string& rows);
  // A track's CSV rows (to rows_), BVH frame and report frame.
  void AddRows(int frame, double time_s, const TrackResult& r, const JointPositions& joints_out,
               const JointPositions& joints_bvh);
  // A track's frame (cm, y up), to its BVH, TRC and glTF (written as they go: memory
  // does not grow with the stream). A track whose write failed is dropped
  // (its temporaries removed) and not made again: its error is reported
  // once, no later frame starts it anew.
  void AddBvhFrame(int track, int frame, const JointPositions& joints);
  void AddTrack(int frame, double time_s, const TrackResult& r, const std::optional<WorldFrame>& world);
  void AddInWorld(int frame, double time_s, const TrackResult& r, const WorldFrame& world);
  void AddPendingInWorld(const WorldFrame& world);

  std::filesystem::path out_;
  OutputFrame frame_ = OutputFrame::kWorld;
  bool csv_wide_ = false;
  std::unique_ptr<AtomicFileWriter> csv_;
  std::unique_ptr<VideoWriter> video_;
  bool video_failed_ = false, csv_failed_ = false;  // a write to it failed: it is not claimed
  bool closed_ = false;
  bool live_ = false;
  int64_t csv_frames_ = 0;  // the writes of rows that were flushed
  bool write_bvh_ = true;
  bool write_trc_ = false;
  bool write_glb_ = false;
  std::array<double, kNumBones> bone_lengths_;
  BvhWriteOptions bvh_options_;
  // A track's BVH and TRC, written as its frames come.
  struct TrackFiles {
    int first_frame = 0;  // the track's first frame: index 0 of its files
    std::unique_ptr<BvhStreamWriter> bvh;
    std::unique_ptr<TrcStreamWriter> trc;
    std::unique_ptr<GltfStreamWriter> glb;
    bool reconstructed = false;  // a frame with finite joints was added
  };
  void CloseTrackFiles(int track, TrackFiles* files, VideoSummary* summary);
  std::map<int, TrackFiles> tracks_;
  // Tracks whose BVH, TRC or glTF write failed (at most one per track, and it ends the run).
  std::set<int> failed_tracks_;
  const WorldFrame level_camera_ = LevelCameraFrame();  // --frame camera's BVH: y up
  struct PendingRows {
    int frame;
    double time_s;
    TrackResult result;
  };
  std::vector<PendingRows> pending_;
  std::string rows_;
  ReportRecorder* report_ = nullptr;
};

}  // namespace plcr
