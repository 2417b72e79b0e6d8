#include "cli/keypoint_options.h"

#include "cli/cli_options.h"
#include "util/error.h"
#include "util/limits.h"

#include <fmt/format.h>

#include <cstdio>

namespace plcr {

void AddKeypointReadOptions(CLI::App& app, KeypointReadArgs& args, const std::string& image_size_default) {
  app.add_option("--keypoint-layout", args.keypoint_layout,
                 "the keypoints' layout when the file cannot say (MMPose's 17 keypoints: coco17 or h36m17); given, "
                 "keypoints of another layout are refused: auto, " +
                     KeypointLayoutNames())
      ->check(CLI::IsMember(NameList("auto, " + KeypointLayoutNames())))
      ->capture_default_str();
  app.add_option("--image-size", args.image_size,
                 "WxH: the size of the images normalized keypoints (MediaPipe, YOLO) are fractions of (default: " +
                     image_size_default + ")");
}

void ResolveKeypointReadArgs(const KeypointReadArgs& args, KeypointReadOptions* read) {
  // A name the parser checked (IsMember).
  if (args.keypoint_layout != "auto") read->layout = KeypointLayoutFromName(args.keypoint_layout).value();
  if (args.image_size.empty()) return;
  char x = 0;
  int consumed = 0;
  if (std::sscanf(args.image_size.c_str(), "%d%c%d%n", &read->image_width, &x, &read->image_height, &consumed) != 3 ||
      x != 'x' || consumed != static_cast<int>(args.image_size.size()) || read->image_width < 1 ||
      read->image_height < 1 || read->image_width > kMaxKeypointImageSide || read->image_height > kMaxKeypointImageSide)
    throw OptionError("--image-size", fmt::format("expected WxH with 1 <= W, H <= {} (e.g. 1920x1080), got '{}'",
                                                  kMaxKeypointImageSide, args.image_size));
}

}  // namespace plcr
