// The options of one `plcr video` run (VideoOptions: what the CLI's flags
// set; docs/formats.md for the inputs, README for the outputs).
#pragma once

#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "reconstruct/one_euro.h"
#include "tracking/tracking.h"
#include "pipeline/video_report.h"
#include "reconstruct/world_trajectory.h"
#include "util/cancel.h"
#include "video/render.h"
#include "video/video_io.h"

#include <cstdint>
#include <optional>
#include <string>

namespace plcr {

// The token RequestVideoStop() cancels (the default of VideoOptions::cancel).
CancelToken ProcessVideoStopToken();

struct VideoOptions {
  // OpenPose folder, COCO results JSON or long CSV; "-" = OpenPose JSON lines
  // on stdin as they arrive (docs/formats.md "Keypoint streams").
  std::string keypoints;
  KeypointFormat format = KeypointFormat::kAuto;
  // keypoints is an OpenPose folder still being written: new files are read
  // in frame order as they appear; the stream ends at the file END or after
  // stream.idle_timeout_seconds without a new file.
  bool follow = false;
  // A stream (stdin or --follow): the idle timeout, the longest line.
  KeypointStreamOptions stream;
  // A stream: > 0 = every frame waits for this many later frames, and a
  // detection whose track has fewer than tracking.min_track_frames
  // detections by then is dropped (an online --min-track-frames, at a latency
  // of this many frames); 0 = no dropping. Streams are never stitched.
  int stream_track_delay = 0;
  // A stream: at most this many tracks in all (0 = no cap; and at most
  // kMaxLiveTracks at once, util/limits.h): a person who would start a track
  // beyond it is dropped, counted in summary.json (tracking.capped_detections).
  // Each track is a BVH file and an entry of summary.json.
  int stream_max_tracks = 1000;
  // Stops the run after the frames in flight (outputs closed, summary.json
  // "interrupted"). By default the process-wide token of RequestVideoStop();
  // give a token of your own to stop one run only.
  CancelToken cancel = ProcessVideoStopToken();
  // Without a video: the size of the images the keypoints are in (0 x 0 = a
  // robust extent of the keypoints, files only; a stream needs it).
  int canvas_width = 0, canvas_height = 0;
  // "" = draw on a blank canvas sized to the keypoints (a robust extent, at
  // most kMaxCanvasWidth x kMaxCanvasHeight; the keypoint frames then span at
  // most kMaxFrameSpan: util/limits.h).
  std::string video;
  std::string out_dir;
  std::string model;  // "" = the bundled model
  std::string method = "default";
  // Detector keypoint offsets (io/mapping_file.h): "auto" = the bundled
  // mapping of the keypoints' layout (models/mapping-<layout>.json) if there
  // is one, "none", or a mapping file.
  std::string mapping = "auto";
  KeypointReadOptions read;
  TrackingOptions tracking;
  // Each frame starts from its track's previous anchor and camera (the
  // method's warm search, ReconstructOptions::warm_*: about half the PMP runs
  // of a cold frame, as accurate after smoothing: docs/results.md "Warm start
  // and smoothing, measured"). Frames are then reconstructed one at a time, a
  // frame's runs in parallel; false = every frame cold, frames in parallel.
  bool warm_start = true;
  // The frame of the CSV and BVH coordinates (pipeline/world_trajectory.h):
  // world (default: y up, metres, the floor at y = 0), camera, or view (cm, no depth).
  WorldOptions world;
  // One body per track: each frame's bone scales (reconstruct/body.h) fitted
  // to its 2D joints, their running mean over the track's frames so far, and
  // every output pose's bones set to the model's lengths times them (constant
  // bone lengths once the estimate settles; the reprojection error reported is then of these joints).
  // Off by default: it trades 2D fit for constant bones (docs/wide-prior.md, "One body per track").
  bool track_body = false;
  // One Euro filter on the 3D joints; defaults chosen by `plcr bench --mode sequence` (docs/results.md).
  bool smoothing = true;
  OneEuroParameters one_euro{3.0, 0.05, 1.0};
  bool write_video = true;  // false: --no-video
  // false: --no-bvh. Each track's BVH is streamed to a temporary beside it
  // as the frames come (BvhStreamWriter: memory flat in the video's length).
  bool write_bvh = true;
  // An OpenSim TRC marker file per track (io/trc_writer.h): the BVH's joints
  // as 18 markers, mm, y up, streamed the same way. --export trc.
  bool write_trc = false;
  // A binary glTF 2.0 file per track (io/gltf_writer.h): the BVH's rig as an
  // animated, skinned armature, metres, y up, streamed the same way. --export glb.
  bool write_glb = false;
  double fps = 0;  // without a video: the keypoints' frame rate (0 = 25)
  EncoderOptions encoder;
  OverlayOptions overlay;
  bool csv_wide = false;  // one row per frame and track instead of per joint
  // report.html (pipeline/video_report.h): the run's page, every frame's
  // joints kept in memory until the end for it (about 250 bytes per track
  // and frame). --report.
  ReportOptions report;
  int max_frames_in_flight = 8;
  int threads = 0;
  bool Check(std::string* error) const;
};

// The table of VideoOptions' fields: VisitVideoOptionFields calls
// visit(field, member) for every member of VideoOptions and of its option
// structs, once each (a canvas or image size, two ints, as one SizeRef), in
// the fingerprint's order. The fingerprint text (pipeline/fingerprint.h) and
// summary.json's "options" (pipeline/video_summary.h) are made from it; the
// layers name each field by `name` (util/option_names.h), the CLI says its flag.
enum class FingerprintUse {
  kNone,                  // changes no output (--out, --threads, ...): not in the fingerprint
  kAlways,                // "key=value" always
  kWhenNotDefault,        // only when not the default (options added after the first fingerprints: they still match)
  kWhenReportNotDefault,  // only with the report and not the default
};
enum class SummaryUse { kNone, kAlways, kWhenNotDefault, kWhenStreaming };

struct VideoOptionField {
  const char* name;  // "tracking.max_gap": the field, as OptionName takes it
  FingerprintUse fingerprint = FingerprintUse::kNone;
  const char* fingerprint_key = "";  // its name in the fingerprint text
  SummaryUse summary = SummaryUse::kNone;
  const char* summary_key = "";  // its key in summary.json's "options"
  // A bool written as one of two words (csv_wide: "long" or "wide"), else "true" / "false".
  const char* false_text = nullptr;
  const char* true_text = nullptr;
};

// Two ints written "WxH" (0x0: not given).
struct SizeRef {
  int& width;
  int& height;
};

// How many members an aggregate has (the largest N for which T{any x N} is valid).
namespace video_options_internal {
struct AnyMember {
  template <class T>
  operator T() const;  // NOLINT: converts to any member type (never called)
};
template <class T, class... A>
constexpr int MemberCount() {
  if constexpr (requires { T{A{}..., AnyMember{}}; })
    return MemberCount<T, A..., AnyMember>();
  else
    return static_cast<int>(sizeof...(A));
}
}  // namespace video_options_internal

// A field's value as the fingerprint writes it: a bool "true"/"false" (or the
// field's two words), numbers exact (%.17g), names of enums, "WxH", "" for a
// layout not given (and for the cancel token, not a value).
std::string VideoOptionText(const VideoOptionField& field, bool value);
std::string VideoOptionText(const VideoOptionField& field, int value);
std::string VideoOptionText(const VideoOptionField& field, int64_t value);
std::string VideoOptionText(const VideoOptionField& field, double value);
std::string VideoOptionText(const VideoOptionField& field, const std::string& value);
std::string VideoOptionText(const VideoOptionField& field, KeypointFormat value);
std::string VideoOptionText(const VideoOptionField& field, const std::optional<KeypointLayout>& value);
std::string VideoOptionText(const VideoOptionField& field, OutputFrame value);
std::string VideoOptionText(const VideoOptionField& field, OverlayPanel value);
std::string VideoOptionText(const VideoOptionField& field, const SizeRef& value);
std::string VideoOptionText(const VideoOptionField& field, const CancelToken& value);

// Every member of VideoOptions, its option structs' members included (the
// compile fails when a struct gains a member the table does not visit).
template <class Visit>
void VisitVideoOptionFields(VideoOptions& o, Visit&& visit) {
  using F = FingerprintUse;
  using S = SummaryUse;
  using video_options_internal::MemberCount;
  static_assert(MemberCount<VideoOptions>() == 32 && MemberCount<KeypointStreamOptions>() == 4 &&
                    MemberCount<KeypointReadOptions>() == 4 && MemberCount<TrackingOptions>() == 8 &&
                    MemberCount<WorldOptions>() == 8 && MemberCount<OneEuroParameters>() == 3 &&
                    MemberCount<EncoderOptions>() == 4 && MemberCount<OverlayOptions>() == 4 &&
                    MemberCount<ReportOptions>() == 2,
                "a member of VideoOptions (or of an option struct in it) is new: add it to this table");
  // In the fingerprint, always (in this order: the fingerprints of earlier runs).
  visit(VideoOptionField{"video.format", F::kAlways, "format"}, o.format);
  visit(VideoOptionField{"video.method", F::kAlways, "method", S::kAlways, "method"}, o.method);
  visit(VideoOptionField{"video.mapping", F::kAlways, "mapping"}, o.mapping);
  visit(VideoOptionField{"read.min_confidence", F::kAlways, "min_confidence", S::kAlways, "min_confidence"},
        o.read.min_confidence);
  visit(VideoOptionField{"tracking.max_cost", F::kAlways, "tracking.max_cost"}, o.tracking.max_cost);
  visit(VideoOptionField{"tracking.max_gap", F::kAlways, "tracking.max_gap"}, o.tracking.max_gap);
  visit(VideoOptionField{"tracking.min_common_joints", F::kAlways, "tracking.min_common_joints"},
        o.tracking.min_common_joints);
  visit(VideoOptionField{"tracking.stitch_max_gap", F::kAlways, "tracking.stitch_max_gap"}, o.tracking.stitch_max_gap);
  visit(VideoOptionField{"tracking.stitch_max_cost", F::kAlways, "tracking.stitch_max_cost"},
        o.tracking.stitch_max_cost);
  visit(VideoOptionField{"tracking.min_track_frames", F::kAlways, "tracking.min_track_frames"},
        o.tracking.min_track_frames);
  visit(VideoOptionField{"video.warm_start", F::kAlways, "warm_start", S::kAlways, "warm_start"}, o.warm_start);
  visit(VideoOptionField{"video.track_body", F::kAlways, "track_body", S::kAlways, "track_body"}, o.track_body);
  visit(VideoOptionField{"video.smoothing", F::kAlways, "smoothing", S::kAlways, "smoothing"}, o.smoothing);
  visit(VideoOptionField{"video.one_euro.min_cutoff", F::kAlways, "one_euro.min_cutoff", S::kAlways,
                         "one_euro_min_cutoff"},
        o.one_euro.min_cutoff);
  visit(VideoOptionField{"video.one_euro.beta", F::kAlways, "one_euro.beta", S::kAlways, "one_euro_beta"},
        o.one_euro.beta);
  visit(VideoOptionField{"video.one_euro.derivative_cutoff", F::kAlways, "one_euro.derivative_cutoff"},
        o.one_euro.derivative_cutoff);
  visit(VideoOptionField{"video.write_video", F::kAlways, "write_video"}, o.write_video);
  visit(VideoOptionField{"video.fps", F::kAlways, "fps"}, o.fps);
  visit(VideoOptionField{"encoder.crf", F::kAlways, "crf", S::kAlways, "crf"}, o.encoder.crf);
  visit(VideoOptionField{"encoder.preset", F::kAlways, "preset", S::kAlways, "preset"}, o.encoder.preset);
  visit(VideoOptionField{"overlay.panel", F::kAlways, "panel", S::kAlways, "panel"}, o.overlay.panel);
  visit(VideoOptionField{"overlay.panel_width", F::kAlways, "panel_width"}, o.overlay.panel_width);
  visit(VideoOptionField{"overlay.draw_detections", F::kAlways, "draw_detections"}, o.overlay.draw_detections);
  visit(VideoOptionField{"video.csv_wide", F::kAlways, "csv_layout", S::kAlways, "csv_layout", "long", "wide"},
        o.csv_wide);
  visit(VideoOptionField{"world.frame", F::kAlways, "frame", S::kAlways, "frame"}, o.world.frame);
  visit(VideoOptionField{"world.focal_px", F::kAlways, "focal_px"}, o.world.focal_px);
  visit(VideoOptionField{"world.fov_deg", F::kAlways, "fov_deg"}, o.world.fov_deg);
  visit(VideoOptionField{"world.perspective", F::kAlways, "perspective"}, o.world.perspective);
  visit(VideoOptionField{"world.ground", F::kAlways, "ground"}, o.world.ground);
  visit(VideoOptionField{"world.ground_frames", F::kAlways, "ground_frames"}, o.world.ground_frames);
  // In the fingerprint only when not the default (added later).
  visit(VideoOptionField{"overlay.panel_scale", F::kWhenNotDefault, "panel_scale"}, o.overlay.panel_scale);
  visit(VideoOptionField{"video.canvas", F::kWhenNotDefault, "canvas"}, SizeRef{o.canvas_width, o.canvas_height});
  visit(VideoOptionField{"video.write_bvh", F::kWhenNotDefault, "bvh", S::kWhenNotDefault, "bvh"}, o.write_bvh);
  visit(VideoOptionField{"video.stream_track_delay", F::kWhenNotDefault, "stream_track_delay"}, o.stream_track_delay);
  visit(VideoOptionField{"encoder.fragmented", F::kWhenNotDefault, "fragmented_mp4", S::kWhenNotDefault,
                         "fragmented_mp4"},
        o.encoder.fragmented);
  visit(VideoOptionField{"video.stream_max_tracks", F::kWhenNotDefault, "stream_max_tracks"}, o.stream_max_tracks);
  visit(VideoOptionField{"world.focal_from_metadata", F::kWhenNotDefault, "focal_from_metadata"},
        o.world.focal_from_metadata);
  visit(VideoOptionField{"world.focal_35mm_mm", F::kWhenNotDefault, "focal_35mm_mm"}, o.world.focal_35mm_mm);
  visit(VideoOptionField{"read.layout", F::kWhenNotDefault, "keypoint_layout"}, o.read.layout);
  visit(VideoOptionField{"read.image_size", F::kWhenNotDefault, "image_size"},
        SizeRef{o.read.image_width, o.read.image_height});
  visit(VideoOptionField{"video.write_trc", F::kWhenNotDefault, "trc", S::kWhenNotDefault, "trc"}, o.write_trc);
  visit(VideoOptionField{"video.write_glb", F::kWhenNotDefault, "glb", S::kWhenNotDefault, "glb"}, o.write_glb);
  visit(VideoOptionField{"video.report", F::kWhenNotDefault, "report", S::kWhenNotDefault, "report"}, o.report.write);
  visit(VideoOptionField{"video.report.max_plot_points", F::kWhenReportNotDefault, "report_plot_points"},
        o.report.max_plot_points);
  // Not in the fingerprint: the inputs (their own fingerprints), where and how fast the run goes.
  visit(VideoOptionField{"video.keypoints", F::kNone, "", S::kAlways, "keypoints"}, o.keypoints);
  visit(VideoOptionField{"video.video", F::kNone, "", S::kAlways, "video"}, o.video);
  visit(VideoOptionField{"model"}, o.model);
  visit(VideoOptionField{"video.follow", F::kNone, "", S::kWhenStreaming, "follow"}, o.follow);
  visit(VideoOptionField{"stream.idle_timeout_seconds", F::kNone, "", S::kWhenStreaming, "idle_timeout_seconds"},
        o.stream.idle_timeout_seconds);
  visit(VideoOptionField{"stream.max_line_bytes"}, o.stream.max_line_bytes);
  visit(VideoOptionField{"stream.poll_seconds"}, o.stream.poll_seconds);
  visit(VideoOptionField{"stream.max_frame_span"}, o.stream.max_frame_span);
  visit(VideoOptionField{"tracking.max_tracks"}, o.tracking.max_tracks);  // set by the run from stream_max_tracks
  visit(VideoOptionField{"tracking.max_live_tracks"}, o.tracking.max_live_tracks);
  visit(VideoOptionField{"encoder.threads"}, o.encoder.threads);  // set by the run from threads
  visit(VideoOptionField{"video.out_dir"}, o.out_dir);
  visit(VideoOptionField{"video.cancel"}, o.cancel);
  visit(VideoOptionField{"video.max_frames_in_flight", F::kNone, "", S::kAlways, "max_frames_in_flight"},
        o.max_frames_in_flight);
  visit(VideoOptionField{"video.threads"}, o.threads);
}

}  // namespace plcr
