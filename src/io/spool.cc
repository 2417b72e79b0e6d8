#include "internal/spool.h"

#include "util/error.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string_view>

namespace plcr {

void AppendToSpool(const std::string& output, const std::string& spool_path, const char* mode, std::string* data) {
  std::FILE* file = nullptr;
  CreateTemporaryFile(spool_path, [&] { return (file = std::fopen(spool_path.c_str(), mode)) != nullptr; });
  if (!file)
    throw OutputError(output, fmt::format("cannot write its temporary {}: {}", spool_path, std::strerror(errno)));
  errno = 0;
  const bool written = std::fwrite(data->data(), 1, data->size(), file) == data->size();
  const int write_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed)
    throw OutputError(output, fmt::format("write failed: {}", std::strerror(write_errno ? write_errno
                                                                            : errno     ? errno
                                                                                        : EIO)));
  data->clear();
}

void CopySpool(const std::string& output, const std::string& spool_path, AtomicFileWriter* file) {
  std::FILE* spool = std::fopen(spool_path.c_str(), "rb");
  if (!spool)
    throw OutputError(output, fmt::format("cannot read its temporary {}: {}", spool_path, std::strerror(errno)));
  std::string piece(size_t{1} << 20, '\0');
  for (;;) {
    const size_t n = std::fread(piece.data(), 1, piece.size(), spool);
    if (n > 0) file->Write(std::string_view(piece.data(), n));
    if (n < piece.size()) break;
  }
  const bool read_failed = std::ferror(spool) != 0;
  std::fclose(spool);
  if (read_failed) throw OutputError(output, "cannot read back its temporary " + spool_path);
}

SpoolReader::SpoolReader(const std::string& output, const std::string& spool_path)
    : output_(output), spool_path_(spool_path), file_(std::fopen(spool_path.c_str(), "rb")) {
  if (!file_)
    throw OutputError(output, fmt::format("cannot read its temporary {}: {}", spool_path, std::strerror(errno)));
}

SpoolReader::~SpoolReader() { std::fclose(file_); }

void SpoolReader::Read(int64_t offset, size_t size, std::string* data) {
  data->resize(size);
  if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0 || std::fread(data->data(), 1, size, file_) != size)
    throw OutputError(output_,
                      fmt::format("cannot read back its temporary {} ({} bytes at {})", spool_path_, size, offset));
}

}  // namespace plcr
