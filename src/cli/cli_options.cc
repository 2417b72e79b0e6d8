#include "cli/cli_options.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <set>

namespace plcr {
namespace {

// 1 for a word BoolValue takes as true, 0 for false, -1 for anything else.
int YesNoWord(std::string_view word) {
  std::string lower(word);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* yes : {"true", "1", "yes", "on"})
    if (lower == yes) return 1;
  for (const char* no : {"false", "0", "no", "off"})
    if (lower == no) return 0;
  return -1;
}

// The value of an old "--NAME VALUE": the next argument unless it is an option (a negative number is a value).
bool IsValueArgument(const std::string& argument) {
  return argument.empty() || argument[0] != '-' ||
         (argument.size() > 1 && (std::isdigit(static_cast<unsigned char>(argument[1])) || argument[1] == '.'));
}

const OldSpelling* FindOldSpelling(std::string_view command, std::string_view name) {
  for (const OldSpelling& s : OldSpellings())
    if (command == s.command && name == s.old_name) return &s;
  return nullptr;
}

std::string Negation(const std::string& flag) { return "--no-" + flag.substr(2); }

}  // namespace

CLI::Validator BoolValue() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (YesNoWord(value) >= 0) return "";
        return "expected true or false (or 1, 0, yes, no, on, off), got '" + value + "'";
      },
      "BOOL");
}

CLI::Option* AddYesNoOption(CLI::App& app, const std::string& names, bool* value, const std::string& help) {
  const std::string first = names.substr(0, names.find(','));
  const std::string all = first.rfind("--no-", 0) == 0 ? names : names + ",!" + Negation(first);
  return app.add_flag(all, *value, *value ? help + " (on by default)" : help)->check(BoolValue().description(""));
}

std::vector<std::string> NameList(std::string_view names) {
  std::vector<std::string> list;
  for (size_t start = 0; start < names.size();) {
    const size_t comma = std::min(names.find(',', start), names.size());
    list.emplace_back(names.substr(start, comma - start));
    start = names.find_first_not_of(' ', comma + 1);
    if (start == std::string_view::npos) break;
  }
  return list;
}

std::string ModelOptionHelp() {
  return "a bundled model's name (default, wide-research; the bundled one even when a file or folder of that name "
         "is in the working folder) or a model file: a path, holding a '/' or ending in .plcr (./default for a "
         "file named default); default: default";
}

CLI::Option* AddModelOption(CLI::App& app, std::string* path) {
  return app.add_option("--model", *path, ModelOptionHelp());
}

const std::vector<OldSpelling>& OldSpellings() {
  // Until 2026-12: the yes/no options that took a value, and --cold beside --warm-start.
  static const std::vector<OldSpelling> spellings = {
      {"video", "--smooth", ""},
      {"video", "--track-body", ""},
      {"video", "--perspective", ""},
      {"video", "--ground", ""},
      {"video", "--cold", "--no-warm-start"},
      {"train", "--use-subspace-count", ""},
      {"train", "--node-mean-column", ""},
      {"train", "--skeleton-per-rig", ""},
      {"eval", "--skeleton-per-rig", ""},
      {"bench", "--all-variants", ""},
  };
  return spellings;
}

RewrittenArguments RewriteOldSpellings(std::string_view command, const std::vector<std::string>& arguments) {
  RewrittenArguments out;
  std::vector<std::string> last;  // the old flags' meanings, after every other argument
  std::set<std::string> warned;
  auto warn = [&](const std::string& name, const std::string& text) {
    if (warned.insert(name).second) out.warnings.push_back(text);
  };
  size_t i = 0;
  for (; i < arguments.size() && arguments[i] != "--"; ++i) {
    const std::string& a = arguments[i];
    const size_t equals = a.find('=');
    const std::string name = a.substr(0, equals);
    const OldSpelling* old = FindOldSpelling(command, name);
    if (old == nullptr) {
      out.arguments.push_back(a);
    } else if (*old->now == '\0') {  // --NAME VALUE
      if (equals != std::string::npos || i + 1 == arguments.size() || !IsValueArgument(arguments[i + 1])) {
        out.arguments.push_back(a);  // the new spelling: --NAME or --NAME=VALUE
        continue;
      }
      const std::string& value = arguments[++i];
      out.arguments.push_back(name + "=" + value);
      const int yes = YesNoWord(value);
      warn(name, fmt::format("'{} {}' is the old spelling of {}", name, value,
                             yes == 1   ? name
                             : yes == 0 ? Negation(name)
                                        : name + "=BOOL"));
    } else {  // an old flag: --cold, --cold=BOOL
      const int yes = equals == std::string::npos ? 1 : YesNoWord(a.substr(equals + 1));
      if (yes < 0) {
        out.arguments.push_back(a);  // refused by the parser as an unknown argument
        continue;
      }
      if (yes == 1 && std::find(last.begin(), last.end(), old->now) == last.end()) last.push_back(old->now);
      warn(name, fmt::format("'{}' is the old spelling of {}", a, yes == 1 ? old->now : "leaving it out"));
    }
  }
  out.arguments.insert(out.arguments.end(), last.begin(), last.end());
  out.arguments.insert(out.arguments.end(), arguments.begin() + static_cast<std::ptrdiff_t>(i), arguments.end());
  return out;
}

void PrintWarning(const std::string& message) { std::fprintf(stderr, "plcr: warning: %s\n", message.c_str()); }

}  // namespace plcr
