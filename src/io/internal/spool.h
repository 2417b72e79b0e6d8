// The rows of a file whose header needs counts known only at the end (a BVH's
// frame count, a TRC's NumFrames), spooled to a temporary beside it and
// copied after the header when the file is closed: memory does not grow with
// the rows. io's stream writers (BvhStreamWriter, TrcStreamWriter,
// GltfStreamWriter) share it.
#pragma once

#include "util/file.h"

#include <cstdint>
#include <cstdio>
#include <string>

namespace plcr {

// Appends *data to the spool file spool_path (mode "wb": made anew, "ab":
// appended; made through CreateTemporaryFile) and clears it. Throws
// OutputError naming output.
void AppendToSpool(const std::string& output, const std::string& spool_path, const char* mode, std::string* data);

// Writes the spool file's bytes into file, a piece at a time. Throws
// OutputError naming output.
void CopySpool(const std::string& output, const std::string& spool_path, AtomicFileWriter* file);

// Reads pieces of a spool file at given offsets (the glTF writer's blocks,
// taken apart channel by channel), the file open from construction to
// destruction. Throws OutputError naming output.
class SpoolReader {
 public:
  SpoolReader(const std::string& output, const std::string& spool_path);
  ~SpoolReader();
  SpoolReader(const SpoolReader&) = delete;
  SpoolReader& operator=(const SpoolReader&) = delete;
  // Exactly size bytes from offset into *data (resized).
  void Read(int64_t offset, size_t size, std::string* data);

 private:
  std::string output_, spool_path_;
  std::FILE* file_ = nullptr;
};

}  // namespace plcr
