// The names the user gave an option under. The layers below the CLI name an
// option by its field ("video.fps", "world.fov_deg", "tracking.min_track_frames")
// in their errors, warnings and notes, through OptionName(); the CLI says once
// what each field is called on its command line (SetOptionName("video.fps",
// "--fps"), src/cli/option_names.cc), so the messages read as the user typed
// them there, and as the field name in a program that links the library.
#pragma once

#include <string>
#include <string_view>

namespace plcr {

// What the user calls `field` (e.g. "--fps"); the field itself when nobody said.
std::string OptionName(std::string_view field);
// Names `field` for the messages from now on (call before the work starts).
void SetOptionName(std::string_view field, std::string_view name);
// True when SetOptionName named `field`.
bool HasOptionName(std::string_view field);

}  // namespace plcr
