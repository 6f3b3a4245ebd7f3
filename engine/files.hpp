#pragma once
// The files of results and batch folders: written whole or not at all, read with errors
// that name the file.
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "solvers/solver.hpp"

namespace rehabopt {

// A results or batch folder, or a file in it, that cannot be used as it is (the CLI's
// exit code 2: the command named the wrong folder, or the folder is damaged).
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file of a results or batch folder that cannot be written (disk full, no permission,
// file too large): the CLI's exit code 1, with the file and the operating system's reason.
// Fatal to a run when it happens inside an evaluation (the record).
class WriteError : public FatalEvaluationError {
 public:
  using FatalEvaluationError::FatalEvaluationError;
};

// "<path>: <what>: <the OS's reason for errno>".
[[noreturn]] void ThrowWriteError(const std::filesystem::path& path, const std::string& what, int error_number);

// The current UTC time in strftime's `format`.
std::string UtcNow(const char* format);

// A file written next to its target (a new file of a unique name) and renamed over it by
// Commit, so a reader never sees half a file; without Commit, or on a failure, nothing is
// left behind but the old file, and WriteError says why. Only a new file or an existing
// regular file is written: any other target (a device, a FIFO, a folder, a symbolic link)
// is a WriteError, and stays as it was.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void Write(std::string_view text);
  void Commit();

 private:
  [[noreturn]] void Fail(int error_number);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
};
void WriteAtomically(const std::filesystem::path& path, const std::string& content);

// Why `path` cannot be written as a file (it exists and is not a regular file), or "".
std::string NotAFileToWrite(const std::filesystem::path& path);

// An output file the command line names (export --output, report --output), refused with a
// RecordError before anything is written: one that is not a new or a regular file, or one
// inside a results or batch folder (with a record, a resolved study or a batch manifest),
// whose files are rehabopt's own, unless its name is one of `allowed` directly in it.
void CheckOutputFile(const std::filesystem::path& output, std::initializer_list<std::string_view> allowed = {});

// A new folder parent/<stamp> (or <stamp>-2, -3, ...), created exclusively: two processes
// started in the same second never get the same one. WriteError when it cannot be made.
std::filesystem::path CreateNewFolder(const std::filesystem::path& parent, const std::string& stamp);

// Ownership of a results or batch folder while this object lives: an exclusive flock on
// DIR/.lock, which the kernel releases when the process ends however it ends. A second
// process is refused with a RecordError that names the owner's PID.
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  static constexpr const char* kFileName = ".lock";

 private:
  int fd_ = -1;
};

// A JSON file; RecordError when it cannot be opened or parsed.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

}  // namespace rehabopt
