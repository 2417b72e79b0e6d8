#include "pipeline/video_options.h"

#include "reconstruct/reconstruct.h"
#include "util/limits.h"

#include <fmt/format.h>

namespace plcr {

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

}  // namespace plcr
