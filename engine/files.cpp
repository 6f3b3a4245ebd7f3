#include "engine/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>
#include <fstream>

namespace rehabopt {

std::string UtcNow(const char* format) {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

void ThrowWriteError(const std::filesystem::path& path, const std::string& what, int error_number) {
  throw WriteError(path.string() + ": " + what + ": " + std::strerror(error_number));
}

std::string NotAFileToWrite(const std::filesystem::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return "";
  return std::string("exists and is not a regular file (") +
         (S_ISDIR(st.st_mode) ? "a folder" : S_ISLNK(st.st_mode) ? "a symbolic link" : "a device, FIFO or socket") +
         "): rehabopt writes only new files and regular files";
}

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  if (const std::string why = NotAFileToWrite(path_); !why.empty()) throw WriteError(path_.string() + ": " + why);
  std::string tmp = path_.string() + ".XXXXXX.tmp";
  fd_ = ::mkostemps(tmp.data(), 4, O_CLOEXEC);  // a new file: never an existing one, whatever it is
  if (fd_ < 0) ThrowWriteError(path_, "cannot write", errno);
  tmp_ = tmp;
  ::fchmod(fd_, 0644);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
}

void AtomicFile::Fail(int error_number) {
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  ::unlink(tmp_.c_str());
  tmp_.clear();
  ThrowWriteError(path_, "cannot write", error_number);
}

void AtomicFile::Write(std::string_view text) {
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail(n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
}

void AtomicFile::Commit() {
  if (::close(std::exchange(fd_, -1)) != 0 || ::rename(tmp_.c_str(), path_.c_str()) != 0) Fail(errno);
  tmp_.clear();
}

void WriteAtomically(const std::filesystem::path& path, const std::string& content) {
  AtomicFile file(path);
  file.Write(content);
  file.Commit();
}

void CheckOutputFile(const std::filesystem::path& output, std::initializer_list<std::string_view> allowed) {
  if (const std::string why = NotAFileToWrite(output); !why.empty()) throw RecordError(output.string() + ": " + why);
  std::error_code ec;
  const std::filesystem::path target = std::filesystem::weakly_canonical(std::filesystem::absolute(output, ec), ec);
  if (ec) return;  // nothing to resolve it against: it cannot be inside a folder either
  for (std::filesystem::path dir = target.parent_path();; dir = dir.parent_path()) {
    for (const char* own : {"record.sqlite", "study.resolved.toml", "batch.json"}) {
      if (!std::filesystem::exists(dir / own, ec)) continue;
      const bool named = dir == target.parent_path() &&
                         std::find(allowed.begin(), allowed.end(), target.filename().string()) != allowed.end();
      if (named) return;
      throw RecordError(output.string() + ": inside the " + (std::string_view(own) == "batch.json" ? "batch" : "results") +
                        " folder " + dir.string() + ", whose files are rehabopt's own: write it elsewhere");
    }
    if (dir == dir.parent_path()) return;
  }
}

std::filesystem::path CreateNewFolder(const std::filesystem::path& parent, const std::string& stamp) {
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) ThrowWriteError(parent, "cannot create the folder", ec.value());
  for (int k = 1; k < 100000; ++k) {
    const std::filesystem::path dir = parent / (k == 1 ? stamp : stamp + "-" + std::to_string(k));
    if (::mkdir(dir.c_str(), 0755) == 0) return dir;
    if (errno != EEXIST) ThrowWriteError(dir, "cannot create the folder", errno);
  }
  throw WriteError(parent.string() + ": no free folder name for " + stamp);
}

FolderLock::FolderLock(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / kFileName;
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) ThrowWriteError(file, "cannot create the lock file", errno);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    // The owner writes its PID right after it locks: give it a moment to (up to 0.2 s).
    std::string pid;
    for (int tries = 0; e == EWOULDBLOCK && pid.empty() && tries < 40; ++tries) {
      if (tries) ::usleep(5000);
      char buf[32] = {};
      if (::pread(fd_, buf, sizeof buf - 1, 0) > 0) pid.assign(buf, std::strcspn(buf, "\n"));
    }
    ::close(fd_);
    if (e == EWOULDBLOCK) {
      throw RecordError(dir.string() + ": in use by another rehabopt process (" +
                        (pid.empty() ? std::string("one that is just starting") : "PID " + pid) +
                        "); wait for it to end, or stop it first");
    }
    ThrowWriteError(file, "cannot lock", e);
  }
  // Written over the old PID, then cut to length: the file is never empty once it had one.
  const std::string mine = std::to_string(::getpid()) + "\n";
  if (::pwrite(fd_, mine.data(), mine.size(), 0) != static_cast<ssize_t>(mine.size()) ||
      ::ftruncate(fd_, static_cast<off_t>(mine.size())) != 0) {
    const int e = errno;
    ::close(fd_);
    ThrowWriteError(file, "cannot write the lock file", e);
  }
}

FolderLock::~FolderLock() { ::close(fd_); }

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw RecordError(path.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw RecordError(path.string() + ": not valid JSON: " + e.what());
  }
}

}  // namespace rehabopt
