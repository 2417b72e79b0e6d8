#include "util/option_names.h"
#include "util/file.h"

#include "util/error.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace plcr {

namespace {

// "256 MiB" (or "1000 bytes" when not a whole number of MiB).
std::string Bytes(int64_t bytes) {
  return bytes % (int64_t{1} << 20) == 0 ? fmt::format("{} MiB", bytes >> 20) : fmt::format("{} bytes", bytes);
}

// The list of CreateTemporaryFile: never destroyed, so that a thread making a
// file while the process exits finds it alive.
struct TemporaryFiles {
  std::mutex mutex;
  std::set<std::string> paths;
};
TemporaryFiles& Temporaries() {
  static TemporaryFiles* const list = new TemporaryFiles;
  return *list;
}

}  // namespace

void CreateTemporaryFile(const std::string& path, const std::function<bool()>& create) {
  TemporaryFiles& list = Temporaries();
  const std::lock_guard<std::mutex> lock(list.mutex);
  if (create()) list.paths.insert(path);
}

void ForgetTemporaryFile(const std::string& path) {
  TemporaryFiles& list = Temporaries();
  const std::lock_guard<std::mutex> lock(list.mutex);
  list.paths.erase(path);
}

void RemoveTemporaryFile(const std::string& path) {
  std::remove(path.c_str());
  ForgetTemporaryFile(path);
}

void RemoveTemporaryFilesAndExit(int status, const std::string& message) {
  TemporaryFiles& list = Temporaries();
  list.mutex.lock();  // held until _Exit: no temporary is made after this
  for (const std::string& path : list.paths) std::remove(path.c_str());
  if (!message.empty()) std::fprintf(stderr, "%s\n", message.c_str());
  std::fflush(stderr);
  std::_Exit(status);
}

std::string ReadFileToString(const std::string& path, int64_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw InputError(path, "no such file");
  if (fs::is_directory(status)) throw InputError(path, "is a directory, expected a file");
  const bool regular = fs::is_regular_file(status);
  if (!regular && !fs::is_fifo(status))
    throw InputError(path, "is not a regular file (a device or a socket), expected a file");
  // A regular file is read at once (asking for one byte more than its size);
  // a pipe, or a file that grows while it is read, in chunks up to one byte
  // past the limit.
  size_t chunk = size_t{1} << 20;
  if (regular) {
    const uintmax_t size = fs::file_size(path, ec);
    if (!ec && size > static_cast<uintmax_t>(max_bytes))
      throw InputError(path,
                       fmt::format("is {} bytes, more than the {} an input file may have", size, Bytes(max_bytes)));
    if (!ec) chunk = static_cast<size_t>(size) + 1;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string contents;
  while (in) {
    const size_t old_size = contents.size();
    contents.resize(old_size + chunk);
    in.read(contents.data() + old_size, static_cast<std::streamsize>(chunk));
    contents.resize(old_size + static_cast<size_t>(in.gcount()));
    if (static_cast<int64_t>(contents.size()) > max_bytes)
      throw InputError(path, fmt::format("has more than the {} an input file may have", Bytes(max_bytes)));
    chunk = size_t{1} << 20;
  }
  if (in.bad()) throw InputError(path, "read error");
  return contents;
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFileWriter writer(path);
  writer.Write(contents);
  writer.Commit();
}

std::string AtomicTemporaryPath(const std::string& path) { return path + ".tmp-" + std::to_string(::getpid()); }

bool ReserveAtomicWrite(const std::string& path, int64_t bytes) {
  const std::string temporary = AtomicTemporaryPath(path);
  int fd = -1;
  CreateTemporaryFile(temporary, [&] {
    fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    return fd >= 0;
  });
  if (fd < 0) return false;
  const bool reserved = ::posix_fallocate(fd, 0, static_cast<off_t>(bytes)) == 0;
  const bool closed = ::close(fd) == 0;
  if (reserved && closed) return true;
  RemoveTemporaryFile(temporary);
  return false;
}

AtomicFileWriter::AtomicFileWriter(const std::string& path) : path_(path), temporary_(AtomicTemporaryPath(path)) {
  CreateTemporaryFile(temporary_, [this] { return (file_ = std::fopen(temporary_.c_str(), "wb")) != nullptr; });
  if (!file_) throw OutputError(path_, std::string("cannot write: ") + std::strerror(errno));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (file_) std::fclose(file_);
  if (file_ || kept_) RemoveTemporaryFile(temporary_);
}

void AtomicFileWriter::Fail(const std::string& what, int error_number) {
  const std::string message = what + std::strerror(error_number ? error_number : EIO);
  if (file_ && keep_flushed_) {
    // Keep the temporary as the last Flush left it: close it (the stream's
    // buffer may still go out, in part), then cut it back there.
    const int fd = ::dup(fileno(file_));
    std::fclose(file_);
    file_ = nullptr;
    kept_ = fd >= 0 && ::ftruncate(fd, static_cast<off_t>(flushed_bytes_)) == 0;
    if (fd >= 0) ::close(fd);
    if (kept_) throw OutputError(path_, message);
  }
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  RemoveTemporaryFile(temporary_);
  throw OutputError(path_, message);
}

void AtomicFileWriter::Write(std::string_view data) {
  PLCR_CHECK_MSG(file_ != nullptr, "AtomicFileWriter::Write after Commit or a failure");
  errno = 0;
  written_bytes_ += static_cast<int64_t>(data.size());
  if (std::fwrite(data.data(), 1, data.size(), file_) != data.size()) Fail("write failed: ", errno);
}

void AtomicFileWriter::Flush() {
  PLCR_CHECK_MSG(file_ != nullptr, "AtomicFileWriter::Flush after Commit or a failure");
  errno = 0;
  if (std::fflush(file_) != 0) Fail("write failed: ", errno);
  flushed_bytes_ = written_bytes_;
}

int64_t AtomicFileWriter::CommitKept() {
  PLCR_CHECK_MSG(file_ == nullptr, "AtomicFileWriter::CommitKept before a failure");
  if (!kept_) throw OutputError(path_, "nothing was kept of it after the write that failed");
  kept_ = false;
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const int saved = errno;
    RemoveTemporaryFile(temporary_);
    throw OutputError(path_, std::string("cannot rename into place: ") + std::strerror(saved));
  }
  ForgetTemporaryFile(temporary_);
  return flushed_bytes_;
}

void AtomicFileWriter::Commit() {
  PLCR_CHECK_MSG(file_ != nullptr, "AtomicFileWriter::Commit twice or after a failure");
  errno = 0;
  const bool flushed = std::fflush(file_) == 0 && ::fsync(fileno(file_)) == 0;
  const int saved_errno = errno;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed) Fail("write failed: ", saved_errno ? saved_errno : errno);
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) Fail("cannot rename into place: ", errno);
  ForgetTemporaryFile(temporary_);
}

std::string PartPath(const std::string& path) { return path + ".part-" + std::to_string(::getpid()); }

bool IsTemporaryOf(const std::string& file_name, const std::string& output_name) {
  if (file_name.size() <= output_name.size() || file_name.compare(0, output_name.size(), output_name) != 0)
    return false;
  const std::string rest = file_name.substr(output_name.size());
  if (rest == ".part") return true;
  for (const std::string prefix : {".part-", ".tmp-"})
    if (rest.size() > prefix.size() && rest.compare(0, prefix.size(), prefix) == 0 &&
        rest.find_first_not_of("0123456789", prefix.size()) == std::string::npos)
      return true;
  return false;
}

void CheckOutputFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw OutputError(path, "an empty file name");
  if (fs::is_directory(path, ec)) throw OutputError(path, "is a directory, expected a file name");
  const fs::path dir = fs::absolute(path, ec).parent_path();
  if (!fs::is_directory(dir, ec)) throw OutputError(path, "its folder does not exist");
  if (::access(dir.c_str(), W_OK) != 0)
    throw OutputError(path, fmt::format("its folder {} is not writable ({})", dir.string(), std::strerror(errno)));
}

void CheckOutputFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  if (dir.empty()) throw OutputError(dir, "an empty folder name");
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  if (fs::exists(status) && !fs::is_directory(status))
    throw OutputError(dir, "exists and is not a folder (give a folder name)");
  if (fs::exists(status)) {
    if (::access(dir.c_str(), W_OK) != 0)
      throw OutputError(dir, std::string("the output folder is not writable (") + std::strerror(errno) + ")");
    return;
  }
  // It will be made: the nearest existing ancestor must be a writable folder.
  fs::path parent = fs::absolute(dir, ec).parent_path();
  while (!parent.empty() && !fs::exists(parent, ec) && parent != parent.parent_path()) parent = parent.parent_path();
  if (fs::exists(parent, ec) && !fs::is_directory(parent, ec))
    throw OutputError(dir, "cannot create the output folder: " + parent.string() + " is a file, not a folder");
  if (fs::is_directory(parent, ec) && ::access(parent.c_str(), W_OK) != 0)
    throw OutputError(
        dir, "cannot create the output folder: " + parent.string() + " is not writable (" + std::strerror(errno) + ")");
}

void CreateOutputFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  CheckOutputFolder(dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw OutputError(dir, "cannot create the output folder: " + (ec ? ec.message() : std::string("unknown reason")));
  }
}

bool SamePath(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec_a, ec_b;
  const fs::path ca = fs::weakly_canonical(fs::absolute(a, ec_a), ec_a);
  const fs::path cb = fs::weakly_canonical(fs::absolute(b, ec_b), ec_b);
  if (ec_a || ec_b) return fs::absolute(a).lexically_normal() == fs::absolute(b).lexically_normal();
  return ca == cb;
}

FolderLock::FolderLock(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / ".plcr.lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw OutputError(dir, std::string("cannot create the lock file .plcr.lock: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error_number = errno;
    char buffer[32] = {};
    const ssize_t n = ::pread(fd_, buffer, sizeof buffer - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (error_number != EWOULDBLOCK)
      throw OutputError(dir, std::string("cannot lock the output folder: ") + std::strerror(error_number));
    const std::string pid =
        n > 0 ? std::string(buffer, static_cast<size_t>(n)).substr(0, std::string(buffer).find('\n')) : "";
    throw OutputError(dir, fmt::format("the output folder is in use by another plcr run{}; wait for it to end or "
                                       "give another {}",
                                       pid.empty() ? std::string() : " (pid " + pid + ")", OptionName("out_dir")));
  }
  // The pid of the holder, for the message of a run that finds it locked.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The lock holds without the pid; a full disk shows up at the outputs.
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

std::string ExecutableDir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec || exe.empty() ? std::string(".") : exe.parent_path().string();
}

}  // namespace plcr
