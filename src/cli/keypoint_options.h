// --keypoint-layout and --image-size: how a keypoint file that cannot say is
// read (KeypointReadOptions::layout, image_width x image_height), for every
// command that reads detector keypoints (video, mapping).
#pragma once

#include "io/keypoints.h"

#include <CLI/CLI.hpp>

#include <string>

namespace plcr {

struct KeypointReadArgs {
  std::string keypoint_layout = "auto";
  std::string image_size;  // "" = not given
};

// image_size_default: what the help says the size is without the option.
void AddKeypointReadOptions(CLI::App& app, KeypointReadArgs& args, const std::string& image_size_default);
// Into read (layout; image size when given). Throws OptionError naming the option.
void ResolveKeypointReadArgs(const KeypointReadArgs& args, KeypointReadOptions* read);

}  // namespace plcr
