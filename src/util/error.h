// Errors in tiers (README "Exit codes"): PLCR_CHECK for bugs; InputError for
// bad files and options, naming the file, the line (or byte offset) and what
// was expected. Exit codes are decided only at the CLI.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace plcr {

// text with every byte that is not printable UTF-8 (invalid UTF-8, C0
// controls but tab, DEL, C1 controls) written as \xNN: what an input's bytes
// may put into a message stays one line a terminal shows and valid for JSON.
std::string PrintableText(const std::string& text);

// A problem with something the user gave us: a file, an option, a value.
class InputError : public std::runtime_error {
 public:
  // where: "file.bvh:12" or "model.plcr: byte 1024" or "--stride"; what: the
  // message. The full text is "where: what", through PrintableText (a file's
  // bytes quoted in a message never reach the terminal or summary.json raw).
  InputError(std::string where, const std::string& what);
  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

// "path:line" (line is 1-based; 0 means no line).
std::string FileLine(const std::string& path, int64_t line);

// An invalid option value: "--name (value): why".
class OptionError : public InputError {
 public:
  OptionError(const std::string& option, const std::string& what) : InputError(option, what) {}
};

// An output that could not be written (permissions, full disk, ...).
class OutputError : public InputError {
 public:
  OutputError(const std::string& path, const std::string& what) : InputError(path, what) {}
};

[[noreturn]] void CheckFailed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace plcr

// A broken invariant inside plcr: a bug, never bad input.
#define PLCR_CHECK(cond)                                                        \
  do {                                                                          \
    if (!(cond)) ::plcr::CheckFailed(#cond, __FILE__, __LINE__, std::string()); \
  } while (0)
#define PLCR_CHECK_MSG(cond, msg)                                       \
  do {                                                                  \
    if (!(cond)) ::plcr::CheckFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
