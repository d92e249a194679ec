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

}  // namespace bingrasp
