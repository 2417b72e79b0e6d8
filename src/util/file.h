// Whole-file reads with clear errors, and atomic writes (temporary name, then
// rename), so a failed run never leaves something that looks complete.
#pragma once

#include "util/limits.h"

#include <cstdint>
#include <cstdio>
#include <functional>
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
  // Hands what was written to the system (fflush): a reader of the temporary file sees it.
  void Flush();
  void Commit();
  // A live output (rows that cannot be made again): a failed Write or Flush
  // (a full disk) keeps the temporary, cut back to what the last successful
  // Flush had written, instead of removing it; CommitKept() then renames it
  // into place. Call before the first Write that may fail.
  void KeepFlushedOnFailure() { keep_flushed_ = true; }
  // After a failure with KeepFlushedOnFailure: the kept temporary renamed
  // over path; returns the bytes kept. Throws OutputError naming path when
  // nothing was kept (it could not be cut back) or the rename fails.
  int64_t CommitKept();

 private:
  [[noreturn]] void Fail(const std::string& what, int error_number);
  std::string path_, temporary_;
  std::FILE* file_ = nullptr;
  bool keep_flushed_ = false;
  bool kept_ = false;          // failed, the temporary kept (cut at flushed_bytes_)
  int64_t written_bytes_ = 0;  // handed to Write so far
  int64_t flushed_bytes_ = 0;  // written_bytes_ at the last successful Flush
};

// The temporary WriteFileAtomically(path) and AtomicFileWriter(path) write:
// path + ".tmp-<pid>".
std::string AtomicTemporaryPath(const std::string& path);
// Makes AtomicTemporaryPath(path) now, `bytes` long (allocated: posix_fallocate),
// so that a later WriteFileAtomically(path) of up to that size, which reuses
// those blocks, finds room on a disk that has filled up meanwhile. False (and
// nothing left) when there is no room for it now.
bool ReserveAtomicWrite(const std::string& path, int64_t bytes);

// The temporary name of an output while it is written: path + ".part-<pid>"
// (unique per process, so two runs never write the same temporary file).
std::string PartPath(const std::string& path);
// True when file_name is the temporary of output_name as plcr writes it
// (output_name + ".part", ".part-<pid>" or ".tmp-<pid>"): left behind only by
// a run that was killed.
bool IsTemporaryOf(const std::string& file_name, const std::string& output_name);

// The temporary files this process is making: every temporary of an output
// (AtomicFileWriter's .tmp-<pid>, ReserveAtomicWrite's, the BVH and video
// writers' .part-<pid>) is made through CreateTemporaryFile, which adds it to
// one process-wide list, and leaves it by ForgetTemporaryFile (renamed into
// place) or RemoveTemporaryFile. RemoveTemporaryFilesAndExit (plcr video's
// second stop signal) removes every file of the list and ends the process;
// from the moment it begins no thread can make a temporary any more, so none
// is left behind by a writer that was just opening one.
//
// Runs create() (which makes the file `path`: fopen, open, avio_open) under
// the list's lock and adds path when it returns true (the file was made).
void CreateTemporaryFile(const std::string& path, const std::function<bool()>& create);
void ForgetTemporaryFile(const std::string& path);
// std::remove(path), then ForgetTemporaryFile(path).
void RemoveTemporaryFile(const std::string& path);
// Removes the listed temporaries (holding the lock until the end), writes
// message (when not empty) and a newline to stderr, and _Exit(status)s.
[[noreturn]] void RemoveTemporaryFilesAndExit(int status, const std::string& message);

// Throws OutputError naming path unless a file can be written there: path is
// not a directory, its folder exists and is writable. For checking an output
// before the work that makes it.
void CheckOutputFile(const std::string& path);

// True when a and b are the same path once ".", ".." and symbolic links are
// resolved (the parts that do not exist yet compared as written).
// Makes the output folder dir (and its parents) unless it exists; throws
// OutputError naming dir and the cause: a file of that name, a parent that
// is a file or not writable, the system's reason, a folder not writable.
void CreateOutputFolder(const std::string& dir);
// The same checks without making anything: before the work starts.
void CheckOutputFolder(const std::string& dir);

bool SamePath(const std::string& a, const std::string& b);

// The folder of the running executable (/proc/self/exe), "." when unknown.
std::string ExecutableDir();

// Holds an exclusive lock on an output folder while it lives: flock on
// DIR/.plcr.lock (created when missing and left in place; it holds the pid of
// the run that has the lock). Another process asking for the same folder gets
// an OutputError at once naming the folder and, when known, the pid of the
// run holding it; the lock goes with the process, even when it is killed.
class FolderLock {
 public:
  explicit FolderLock(const std::string& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace plcr
