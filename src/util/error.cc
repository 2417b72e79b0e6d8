#include "util/error.h"

#include <cstdio>
#include <cstdlib>

namespace plcr {

InputError::InputError(std::string where, const std::string& what)
    : std::runtime_error(where.empty() ? what : where + ": " + what), where_(std::move(where)) {}

std::string FileLine(const std::string& path, int64_t line) {
  if (line <= 0) return path;
  return path + ":" + std::to_string(line);
}

void CheckFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "plcr: internal error (a bug, please report): %s:%d: check failed: %s%s%s\n",
               file, line, expr, msg.empty() ? "" : ": ", msg.c_str());
  std::abort();
}

}  // namespace plcr
