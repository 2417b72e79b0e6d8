// Whole-file reads with clear errors, and atomic writes (temporary name, then
// rename), so a failed run never leaves something that looks complete.
#pragma once

#include "util/limits.h"

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace plcr {

// Throws InputError naming the path: missing, a directory, not a regular file
// or a pipe (a device such as /dev/zero, a socket), unreadable, or more than
// max_bytes (a pipe is read up to max_bytes + 1).
std::string ReadFileToString(const std::string& path, int64_t max_bytes = kMaxInputFileBytes);
// Writes path + ".tmp-<pid>" then renames it over path; throws OutputError on failure.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// The same, piece by piece (memory does not grow with the file): Write()s go
// to path + ".tmp-<pid>", Commit() flushes, syncs and renames it over path.
// Destroyed without Commit() (an error, an exception), the temporary file is
// removed. Throws OutputError naming path.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void Write(std::string_view data);
  void Commit();

 private:
  [[noreturn]] void Fail(const std::string& what, int error_number);
  std::string path_, temporary_;
  std::FILE* file_ = nullptr;
};

}  // namespace plcr
