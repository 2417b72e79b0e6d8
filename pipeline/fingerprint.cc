#include "pipeline/fingerprint.h"

#include <fmt/format.h>

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>

namespace plcr {
namespace {

namespace fs = std::filesystem;

int64_t MtimeNs(const struct stat& st) {
  return static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
}

}  // namespace

nlohmann::json InputFingerprint(const std::string& role, const std::string& path) {
  nlohmann::json j = {{"role", role}, {"path", path}};
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0) {
    j["missing"] = true;
    return j;
  }
  if (S_ISDIR(st.st_mode)) {
    int64_t size = 0, mtime = MtimeNs(st);
    int files = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      struct stat fst {};
      if (::stat(e.path().c_str(), &fst) != 0 || !S_ISREG(fst.st_mode)) continue;
      size += fst.st_size;
      mtime = std::max(mtime, MtimeNs(fst));
      ++files;
    }
    j["size"] = size;
    j["mtime_ns"] = mtime;
    j["files"] = files;
  } else {
    j["size"] = static_cast<int64_t>(st.st_size);
    j["mtime_ns"] = MtimeNs(st);
  }
  return j;
}

std::string VideoOptionsText(const VideoOptions& o) {
  // One "name=value" a line, in a fixed order; %.17g keeps every double exact.
  std::string s;
  auto add = [&s](const char* name, const std::string& value) { s += fmt::format("{}={}\n", name, value); };
  auto num = [](double v) { return fmt::format("{:.17g}", v); };
  add("format", std::string(KeypointFormatName(o.format)));
  add("method", o.method);
  add("mapping", o.mapping);
  add("min_confidence", num(o.read.min_confidence));
  add("tracking.max_cost", num(o.tracking.max_cost));
  add("tracking.max_gap", std::to_string(o.tracking.max_gap));
  add("tracking.min_common_joints", std::to_string(o.tracking.min_common_joints));
  add("tracking.stitch_max_gap", std::to_string(o.tracking.stitch_max_gap));
  add("tracking.stitch_max_cost", num(o.tracking.stitch_max_cost));
  add("tracking.min_track_frames", std::to_string(o.tracking.min_track_frames));
  add("warm_start", o.warm_start ? "true" : "false");
  add("track_body", o.track_body ? "true" : "false");
  add("smoothing", o.smoothing ? "true" : "false");
  add("one_euro.min_cutoff", num(o.one_euro.min_cutoff));
  add("one_euro.beta", num(o.one_euro.beta));
  add("one_euro.derivative_cutoff", num(o.one_euro.derivative_cutoff));
  add("write_video", o.write_video ? "true" : "false");
  add("fps", num(o.fps));
  add("crf", std::to_string(o.encoder.crf));
  add("preset", o.encoder.preset);
  add("panel", OverlayPanelName(o.overlay.panel));
  add("panel_width", std::to_string(o.overlay.panel_width));
  add("draw_detections", o.overlay.draw_detections ? "true" : "false");
  add("csv_layout", o.csv_wide ? "wide" : "long");
  add("frame", OutputFrameName(o.world.frame));
  add("focal_px", num(o.world.focal_px));
  add("fov_deg", num(o.world.fov_deg));
  add("perspective", o.world.perspective ? "true" : "false");
  add("ground", o.world.ground ? "true" : "false");
  add("ground_frames", std::to_string(o.world.ground_frames));
  if (o.overlay.panel_scale != 1) add("panel_scale", num(o.overlay.panel_scale));
  // Options added with the streams: only when not their default, so that the
  // fingerprints of earlier runs still match.
  if (o.canvas_width > 0) add("canvas", fmt::format("{}x{}", o.canvas_width, o.canvas_height));
  if (!o.write_bvh) add("bvh", "false");
  if (o.stream_track_delay > 0) add("stream_track_delay", std::to_string(o.stream_track_delay));
  if (o.encoder.fragmented) add("fragmented_mp4", "true");
  if (o.stream_max_tracks != VideoOptions().stream_max_tracks)
    add("stream_max_tracks", std::to_string(o.stream_max_tracks));
  // The focal length's sources besides focal_px and fov_deg (the video's metadata is its input fingerprint).
  if (!o.world.focal_from_metadata) add("focal_from_metadata", "false");
  if (o.world.focal_35mm_mm > 0) add("focal_35mm_mm", num(o.world.focal_35mm_mm));
  // The detector layouts' reading (only when given).
  if (o.read.layout) add("keypoint_layout", std::string(KeypointLayoutName(*o.read.layout)));
  if (o.read.image_width > 0) add("image_size", fmt::format("{}x{}", o.read.image_width, o.read.image_height));
  if (o.write_trc) add("trc", "true");
  if (o.write_glb) add("glb", "true");
  if (o.report.write) add("report", "true");
  if (o.report.write && o.report.max_plot_points != ReportOptions().max_plot_points)
    add("report_plot_points", std::to_string(o.report.max_plot_points));
  return s;
}

std::string Fnv1a64Hex(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
}

nlohmann::json VideoInputFingerprints(const VideoOptions& options, const std::string& model_path) {
  nlohmann::json inputs = nlohmann::json::array();
  inputs.push_back(InputFingerprint("keypoints", options.keypoints));
  if (!options.video.empty()) inputs.push_back(InputFingerprint("video", options.video));
  inputs.push_back(InputFingerprint("model", model_path));
  return inputs;
}

nlohmann::json VideoFingerprint(const VideoOptions& options, const nlohmann::json& inputs) {
  const std::string text = VideoOptionsText(options);
  return {{"inputs", inputs}, {"options", Fnv1a64Hex(text)}, {"options_text", text}};
}

}  // namespace plcr
