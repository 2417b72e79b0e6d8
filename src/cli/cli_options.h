// How plcr's commands spell their options, in one place: a yes/no option is a
// flag (--NAME yes, --no-NAME no, --NAME=BOOL in scripts), --model is
// registered by one function, and the old spellings of earlier releases are
// rewritten into the new ones before parsing, with one warning each.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace plcr {

// The line every command's --help (and the README's commands section) says about yes/no options.
inline constexpr const char* kYesNoOptionsHelp =
    "Yes/no options are flags: --NAME turns one on, --no-NAME off (--NAME=true|false too, e.g. from a batch "
    "manifest); the spellings of earlier releases still work, with a warning.";

// The check of a yes/no value (--NAME=BOOL): only true, false, 1, 0, yes, no, on, off (any case), never CLI11's
// "any number > 0 is true" ("--perspective=2" is refused, exit 3).
CLI::Validator BoolValue();

// A yes/no option: a flag --NAME (names: "--NAME" or "--NAME,-x") that sets *value true, its negation --no-NAME
// (unless NAME starts with "no-": --no-video is turned off by --no-video=false) that sets it false, and
// --NAME=BOOL. The help says the default when it is "on".
CLI::Option* AddYesNoOption(CLI::App& app, const std::string& names, bool* value, const std::string& help);

// The names of a list "a, b, c" (KeypointFormatNames()) as CLI::IsMember takes them.
std::vector<std::string> NameList(std::string_view names);

// The help of --model (and of plcr model info's argument): how a name and a path are told apart.
std::string ModelOptionHelp();
// --model PATH|NAME into *path (video, lift, bench, mapping).
CLI::Option* AddModelOption(CLI::App& app, std::string* path);

// A spelling of an earlier release that still works, for one command: an option that took a value where it is a
// flag now ("--smooth false" is "--no-smooth"), or a flag that is another option's negation now ("--cold" is
// "--no-warm-start").
struct OldSpelling {
  const char* command;   // "video"
  const char* old_name;  // "--smooth", "--cold"
  // "" = old_name took a value (--NAME VALUE -> --NAME=VALUE); else the flag that old_name means now, put last
  // among the arguments (the old flag overrode the new one wherever it stood).
  const char* now;
};
const std::vector<OldSpelling>& OldSpellings();

// The arguments of one command (after its name, in order) with its old spellings rewritten, and one warning per
// old spelling used ("--smooth false is the old spelling of --no-smooth"). Arguments after "--" are left alone
// (plcr batch's options for its clips are checked, and warned about, by each clip's plcr video).
struct RewrittenArguments {
  std::vector<std::string> arguments;
  std::vector<std::string> warnings;
};
RewrittenArguments RewriteOldSpellings(std::string_view command, const std::vector<std::string>& arguments);

// A warning on stderr ("plcr: warning: ..."), printed even with --quiet: every command's warnings go through it.
void PrintWarning(const std::string& message);

}  // namespace plcr
