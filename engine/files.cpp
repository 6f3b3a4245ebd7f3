#include "engine/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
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

void WriteAtomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowWriteError(path, "cannot write", errno);
  auto fail = [&](int error_number) {
    ::close(fd);
    ::unlink(tmp.c_str());
    ThrowWriteError(path, "cannot write", error_number);
  };
  for (std::size_t done = 0; done < content.size();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    ThrowWriteError(path, "cannot write", e);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    ThrowWriteError(path, "cannot write", e);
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
    char pid[32] = {};
    [[maybe_unused]] const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
    ::close(fd_);
    if (e == EWOULDBLOCK) {
      throw RecordError(dir.string() + ": in use by another rehabopt process (PID " +
                        std::string(pid, std::strcspn(pid, "\n")) + "); wait for it to end, or stop it first");
    }
    ThrowWriteError(file, "cannot lock", e);
  }
  const std::string mine = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, mine.data(), mine.size(), 0) != static_cast<ssize_t>(mine.size())) {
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
