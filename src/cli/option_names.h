// What each option field of the layers (util/option_names.h) is called on
// plcr's command line: one table, set once by main before any command runs.
#pragma once

#include <string_view>
#include <utility>
#include <vector>

namespace plcr {

// (field, flag) of every field the layers name in their messages.
const std::vector<std::pair<std::string_view, std::string_view>>& CommandLineOptionNames();
// SetOptionName for each of them.
void NameOptionsAsOnTheCommandLine();

}  // namespace plcr
