#include "formats/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "formats/dataset_lock.h"
#include "formats/error.h"

namespace fs = std::filesystem;

namespace bingrasp {

std::string TemporaryPathFor(const std::string& path, const std::string& suffix) {
  static std::atomic<long long> counter{0};
  // pid and host let a later run tell a dead writer's leftovers from a live run's file.
  static const std::string host = HostName();
  return path + ".tmp-" + std::to_string(static_cast<long long>(getpid())) + "-" +
         std::to_string(counter.fetch_add(1)) + "@" + host + suffix;
}

void CommitTemporary(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw WorkError(path +
                    ": cannot rename the finished temporary file into place: " + ec.message());
  }
}

void WriteFileAtomic(const std::string& path, const void* data, size_t size) {
  const std::string tmp = TemporaryPathFor(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw WorkError(path + ": cannot create the file (" + std::strerror(errno) +
                    "; is the folder writable?)");
  }
  const char* bytes = static_cast<const char*>(data);
  size_t done = 0;
  int err = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, bytes + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    throw WorkError(path + ": cannot write the file (" + std::to_string(size) +
                    " bytes): " + std::strerror(err));
  }
  CommitTemporary(tmp, path);
}

std::string CreateStagingFolder(const std::string& target, std::vector<std::string>* removed) {
  const fs::path path = fs::absolute(target);
  std::vector<std::string> gone =
      RemoveDeadTemporaries(path.parent_path().string(), path.filename().string());
  if (removed != nullptr) removed->insert(removed->end(), gone.begin(), gone.end());
  const std::string staging = TemporaryPathFor(path.string());
  std::error_code ec;
  if (!fs::create_directory(staging, ec)) {
    throw WorkError(staging + ": cannot create the staging folder (" +
                    (ec ? ec.message() : std::string("it exists")) + ")");
  }
  return staging;
}

void CommitStagingFolder(const std::string& staging, const std::string& target) {
  std::error_code ec;
  std::string old;
  if (fs::exists(target, ec)) {
    old = TemporaryPathFor(fs::absolute(target).string(), ".old");
    fs::rename(target, old, ec);
    if (ec) throw WorkError(target + ": cannot move the old folder aside (" + ec.message() + ")");
  }
  fs::rename(staging, target, ec);
  if (ec) {
    const std::string why = ec.message();
    if (!old.empty()) fs::rename(old, target, ec);
    throw WorkError(target + ": cannot rename the finished folder into place (" + why + ")");
  }
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace bingrasp
