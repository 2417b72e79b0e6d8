#include "pipeline/video_options.h"

#include "reconstruct/reconstruct.h"
#include "util/limits.h"
#include "util/option_names.h"

#include <fmt/format.h>

namespace plcr {

std::string VideoOptionText(const VideoOptionField& field, bool value) {
  if (field.true_text != nullptr) return value ? field.true_text : field.false_text;
  return value ? "true" : "false";
}
std::string VideoOptionText(const VideoOptionField&, int value) { return std::to_string(value); }
std::string VideoOptionText(const VideoOptionField&, int64_t value) { return std::to_string(value); }
std::string VideoOptionText(const VideoOptionField&, double value) { return fmt::format("{:.17g}", value); }
std::string VideoOptionText(const VideoOptionField&, const std::string& value) { return value; }
std::string VideoOptionText(const VideoOptionField&, KeypointFormat value) {
  return std::string(KeypointFormatName(value));
}
std::string VideoOptionText(const VideoOptionField&, const std::optional<KeypointLayout>& value) {
  return value ? std::string(KeypointLayoutName(*value)) : std::string();
}
std::string VideoOptionText(const VideoOptionField&, OutputFrame value) { return OutputFrameName(value); }
std::string VideoOptionText(const VideoOptionField&, OverlayPanel value) { return OverlayPanelName(value); }
std::string VideoOptionText(const VideoOptionField&, const SizeRef& value) {
  return fmt::format("{}x{}", value.width, value.height);
}
std::string VideoOptionText(const VideoOptionField&, const CancelToken&) { return ""; }

bool VideoOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const std::string keypoints_name = OptionName("video.keypoints"), follow_name = OptionName("video.follow");
  if (keypoints.empty()) return fail(keypoints_name + " is required");
  if (!world.Check(error)) return false;
  if (out_dir.empty()) return fail(OptionName("video.out_dir") + " is required");
  // A BVH frame lasts at most an hour (BvhWriteOptions), the video encoder takes up to 1000 fps.
  if (!(fps == 0 || (fps >= 1.0 / 3600 && fps <= 1000)))
    return fail(fmt::format("{} must be 0 (the video's rate, or 25) or in [1/3600, 1000], got {}",
                            OptionName("video.fps"), fps));
  if (max_frames_in_flight < 1 || max_frames_in_flight > 1024)
    return fail(
        fmt::format("{} must be in [1, 1024], got {}", OptionName("video.max_frames_in_flight"), max_frames_in_flight));
  if (follow && keypoints == "-")
    return fail(fmt::format("{} reads a folder as it is written, not stdin ({} -)", follow_name, keypoints_name));
  if (keypoints == "-" && video == "-")
    return fail(fmt::format("{} - and {} - cannot both read stdin", keypoints_name, OptionName("video.video")));
  if (stream_max_tracks < 0)
    return fail(
        fmt::format("{} must be >= 0 (0 = no cap), got {}", OptionName("video.stream_max_tracks"), stream_max_tracks));
  if (stream_track_delay < 0 || stream_track_delay > 1000)
    return fail(fmt::format("{} must be in [0, 1000] frames, got {}", OptionName("video.stream_track_delay"),
                            stream_track_delay));
  const bool stream_input = follow || keypoints == "-";
  const std::string a_stream = fmt::format("a keypoint stream ({} - or {})", keypoints_name, follow_name);
  if (stream_input && format != KeypointFormat::kAuto && format != KeypointFormat::kOpenPose)
    return fail(
        fmt::format("{} {}: {} is OpenPose JSON", OptionName("video.format"), KeypointFormatName(format), a_stream));
  const std::string canvas_name = OptionName("video.canvas");
  if ((canvas_width == 0) != (canvas_height == 0) || canvas_width < 0 || canvas_height < 0 ||
      canvas_width > kMaxCanvasWidth || canvas_height > kMaxCanvasHeight)
    return fail(fmt::format("{} must be WxH with 1 <= W <= {} and 1 <= H <= {}, got {}x{}", canvas_name,
                            kMaxCanvasWidth, kMaxCanvasHeight, canvas_width, canvas_height));
  if (stream_input && video.empty() && canvas_width == 0)
    return fail(
        fmt::format("{} without {} needs {} WxH, the size of the images the keypoints are in (the outputs' "
                    "origin is the image centre)",
                    a_stream, OptionName("video.video"), canvas_name));
  if (threads < 0 || threads > 1024)
    return fail(fmt::format("{} must be in [0, 1024], got {}", OptionName("video.threads"), threads));
  ReconstructOptions r;
  std::string why;
  if (!ReconstructOptionsForMethod(method, &r, &why)) return fail(OptionName("video.method") + ": " + why);
  if (!read.Check(&why) || !tracking.Check(&why) || !encoder.Check(&why) || !overlay.Check(&why) ||
      !stream.Check(&why) || !report.Check(&why))
    return fail(why);
  if (!(one_euro.min_cutoff > 0 && one_euro.min_cutoff <= 1000))
    return fail(fmt::format("{} must be in (0, 1000] Hz, got {:g}", OptionName("video.one_euro.min_cutoff"),
                            one_euro.min_cutoff));
  if (!(one_euro.beta >= 0 && one_euro.beta <= 1000))
    return fail(fmt::format("{} must be in [0, 1000], got {:g}", OptionName("video.one_euro.beta"), one_euro.beta));
  return true;
}

}  // namespace plcr
