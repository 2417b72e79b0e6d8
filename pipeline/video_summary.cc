#include "pipeline/video_summary.h"

#include "util/limits.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace plcr {

namespace {

// -0.0 in summary.json is 0 (a value whose sign is rounding noise).
void ClearNegativeZeros(nlohmann::json* j) {
  if (j->is_number_float()) {
    if (j->get<double>() == 0) *j = 0.0;
    return;
  }
  if (j->is_structured())
    for (nlohmann::json& child : *j) ClearNegativeZeros(&child);
}

// A field's value in summary.json: numbers and bools as such (a bool with two words as its word), the rest as the
// fingerprint writes it.
nlohmann::json FieldJson(const VideoOptionField& field, bool value) {
  if (field.true_text != nullptr) return VideoOptionText(field, value);
  return value;
}
nlohmann::json FieldJson(const VideoOptionField&, int value) { return value; }
nlohmann::json FieldJson(const VideoOptionField&, int64_t value) { return value; }
nlohmann::json FieldJson(const VideoOptionField&, double value) { return value; }
template <class T>
nlohmann::json FieldJson(const VideoOptionField& field, const T& value) {
  return VideoOptionText(field, value);
}

// (field, value) of the fields of the table (video_options.h) with a summary key, in its order.
std::vector<std::pair<VideoOptionField, nlohmann::json>> SummaryFields(const VideoOptions& options) {
  VideoOptions copy = options;
  std::vector<std::pair<VideoOptionField, nlohmann::json>> fields;
  VisitVideoOptionFields(copy, [&fields](const VideoOptionField& field, const auto& value) {
    if (field.summary != SummaryUse::kNone) fields.emplace_back(field, FieldJson(field, value));
  });
  return fields;
}

// The options of the table with a summary key, and what the run found: the keypoints' format and layout, the
// mapping file.
nlohmann::json OptionsJson(const VideoSummary& s, const VideoOptions& o) {
  static const std::vector<std::pair<VideoOptionField, nlohmann::json>> defaults = SummaryFields(VideoOptions());
  const std::vector<std::pair<VideoOptionField, nlohmann::json>> fields = SummaryFields(o);
  nlohmann::json j = nlohmann::json::object();
  for (size_t i = 0; i < fields.size(); ++i) {
    const auto& [field, value] = fields[i];
    if (field.summary == SummaryUse::kAlways ||
        (field.summary == SummaryUse::kWhenNotDefault && value != defaults[i].second) ||
        (field.summary == SummaryUse::kWhenStreaming && s.streaming))
      j[field.summary_key] = value;
  }
  j["format"] = std::string(KeypointFormatName(s.format));
  j["layout"] = std::string(KeypointLayoutName(s.layout));
  j["mapping"] = s.mapping_path.empty() ? std::string("none") : s.mapping_path;
  return j;
}

nlohmann::json CoordinatesJson(const VideoSummary& s, const VideoOptions& o) {
  const CoordinatesSummary& c = s.coordinates;
  nlohmann::json j = {{"frame", OutputFrameName(o.world.frame)},
                      {"units", "m"},
                      {"focal_px", c.focal_px},
                      {"focal_from", c.focal_from},
                      {"perspective", o.world.perspective}};
  if (o.world.frame == OutputFrame::kWorld) {
    j["ground"] = o.world.ground;
    if (o.world.ground) j["ground_poses"] = c.ground_poses;
    if (c.camera_height_m) j["camera_height_m"] = *c.camera_height_m;
    if (c.up_in_camera) j["up_in_camera"] = {c.up_in_camera->x(), c.up_in_camera->y(), c.up_in_camera->z()};
  }
  return j;
}

nlohmann::json InputJson(const VideoSummary& s, const VideoOptions& o) {
  nlohmann::json j = {{"keypoint_frames", s.keypoint_frames},
                      {"detections", s.detections},
                      {"tracked_in_file", s.tracked_in_file},
                      {"video_frames", s.video_frames},
                      {"frames_without_keypoints", s.frames_without_keypoints},
                      {"keypoint_frames_beyond_video", s.keypoint_frames_beyond_video},
                      {"confidences_clamped", s.confidences_clamped},
                      {"video_truncated", s.video_truncated},
                      {"keypoints_outside_frame", s.keypoints_outside_frame},
                      {"width", s.width},
                      {"height", s.height},
                      {"rotation_degrees", s.rotation_degrees},
                      {"fps", s.fps}};
  if (s.stream) {
    const KeypointStreamStats& st = s.stream->stats;
    j["stream"] = {{"source", s.stream->source},
                   {o.follow ? "files" : "lines", st.lines},
                   {"skipped", st.skipped},
                   {"frames_backwards", st.frames_backwards},
                   {"skips", st.skips},
                   {"ended_mid_line", st.ended_mid_line},
                   {"ended_by", s.stream->ended_by}};
  }
  if (!s.video_ended_by.empty()) j["video_ended_by"] = s.video_ended_by;
  return j;
}

nlohmann::json TrackingJson(const VideoSummary& s, const VideoOptions& o) {
  const TrackingSummary& t = s.tracking;
  nlohmann::json j = {{"tracks", t.tracks},
                      {"births", t.births},
                      {"deaths", t.deaths},
                      {"stitched", t.stitched},
                      {"dropped_tracks", t.dropped_tracks},
                      {"dropped_detections", t.dropped_detections}};
  if (s.streaming) {
    j["mode"] = "online";
    j["stream_track_delay"] = o.stream_track_delay;
    j["poor_detections"] = t.poor_detections;
    j["capped_detections"] = t.capped_detections;
    j["max_tracks"] = o.stream_max_tracks;
    j["max_live_tracks"] = kMaxLiveTracks;
  }
  return j;
}

}  // namespace

nlohmann::json VideoSummary::ToJson(const VideoOptions& options) const {
  nlohmann::json j;
  j["status"] = !error.empty() ? "failed" : interrupted ? "interrupted" : "complete";
  if (!error.empty()) j["error"] = error;
  if (!notes.empty()) j["notes"] = notes;
  if (!warnings.empty()) j["warnings"] = warnings;
  j["model"] = {{"path", model_path}, {"id", model_id}};
  j["options"] = OptionsJson(*this, options);
  if (options.world.frame != OutputFrame::kView) j["coordinates"] = CoordinatesJson(*this, options);
  j["input"] = InputJson(*this, options);
  j["tracking"] = TrackingJson(*this, options);
  nlohmann::json per_track = nlohmann::json::object();
  for (const auto& [track, ts] : tracks)
    per_track[std::to_string(track)] = {{"frames", ts.frames},
                                        {"failed_frames", ts.failed_frames},
                                        {"first_frame", ts.first_frame},
                                        {"last_frame", ts.last_frame},
                                        {"mean_reprojection_error_px", std::isfinite(ts.mean_reprojection_error)
                                                                           ? nlohmann::json(ts.mean_reprojection_error)
                                                                           : nlohmann::json(nullptr)}};
  j["tracks"] = per_track;
  j["timing"] = {{"total_seconds", total_seconds},
                 {"read_seconds", read_seconds},
                 {"reconstruct_cpu_seconds", reconstruct_seconds},
                 {"frames", frames},
                 {"frames_per_second", frames / std::max(total_seconds, 1e-9)},
                 {"threads", threads}};
  j["outputs"] = outputs;
  j["fingerprint"] = fingerprint;
  ClearNegativeZeros(&j);
  return j;
}

}  // namespace plcr
