#include "formats/dataset_lock.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "formats/error.h"

namespace fs = std::filesystem;

namespace bingrasp {

DatasetLock::DatasetLock(const std::string& dataset_dir)
    : path_((fs::path(dataset_dir) / ".bingrasp.lock").string()) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    throw WorkError(path_ + ": cannot open the dataset lock file: " + std::strerror(errno));
  }
}

DatasetLock::~DatasetLock() {
  if (fd_ >= 0) ::close(fd_);
}

bool DatasetLock::Apply(int64_t slot, short type, bool wait) {
  struct flock fl;
  std::memset(&fl, 0, sizeof(fl));
  fl.l_type = type;
  fl.l_whence = SEEK_SET;
  fl.l_start = slot;
  fl.l_len = 1;
  while (true) {
    if (::fcntl(fd_, wait ? F_OFD_SETLKW : F_OFD_SETLK, &fl) == 0) return true;
    if (errno == EINTR) continue;
    if (!wait && (errno == EAGAIN || errno == EACCES)) return false;
    throw WorkError(path_ + ": cannot lock: " + std::strerror(errno));
  }
}

bool DatasetLock::TryLock(int64_t slot, bool exclusive) {
  return Apply(slot, exclusive ? F_WRLCK : F_RDLCK, false);
}

void DatasetLock::Lock(int64_t slot, bool exclusive) {
  Apply(slot, exclusive ? F_WRLCK : F_RDLCK, true);
}

void DatasetLock::Unlock(int64_t slot) {
  try {
    Apply(slot, F_UNLCK, false);
  } catch (const WorkError&) {
    // Unlocking cannot meaningfully fail; closing the file releases everything anyway.
  }
}

std::string HostName() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  std::string host = buf;
  const size_t dot = host.find('.');
  if (dot != std::string::npos) host.resize(dot);
  return host.empty() ? "unknown" : host;
}

bool ParseTemporaryName(const std::string& name, TemporaryName* out) {
  const size_t tmp = name.rfind(".tmp-");
  if (tmp == std::string::npos || tmp == 0) return false;
  size_t pos = tmp + 5;
  auto digits = [&](long long* value) {
    const size_t start = pos;
    long long v = 0;
    while (pos < name.size() && name[pos] >= '0' && name[pos] <= '9') {
      v = v * 10 + (name[pos] - '0');
      ++pos;
    }
    *value = v;
    return pos > start;
  };
  long long pid = 0, counter = 0;
  if (!digits(&pid) || pos >= name.size() || name[pos] != '-') return false;
  ++pos;
  if (!digits(&counter) || pos >= name.size() || name[pos] != '@') return false;
  ++pos;
  // The host runs up to the suffix (a '.' never appears in a short host name).
  const size_t end = name.find('.', pos);
  out->host = name.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
  if (out->host.empty()) return false;
  out->pid = pid;
  out->target = name.substr(0, tmp);
  return true;
}

bool ProcessAlive(long long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

std::vector<std::string> RemoveDeadTemporaries(const std::string& folder,
                                               const std::string& target_name) {
  std::vector<std::string> removed;
  const std::string host = HostName();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    TemporaryName t;
    if (!ParseTemporaryName(entry.path().filename().string(), &t)) continue;
    if (t.host != host || ProcessAlive(t.pid)) continue;
    if (!target_name.empty() && t.target != target_name) continue;
    if (fs::remove_all(entry.path(), ec) > 0 && !ec) removed.push_back(entry.path().string());
  }
  return removed;
}

std::vector<std::string> RemoveTemporariesOf(const std::string& folder,
                                             const std::string& scene_stem) {
  std::vector<std::string> removed;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    TemporaryName t;
    if (!ParseTemporaryName(entry.path().filename().string(), &t)) continue;
    const bool of_scene =
        t.target.rfind(scene_stem, 0) == 0 && t.target.size() > scene_stem.size() &&
        (t.target[scene_stem.size()] == '.' || t.target[scene_stem.size()] == '_');
    if (!of_scene) continue;
    if (fs::remove(entry.path(), ec)) removed.push_back(entry.path().string());
  }
  return removed;
}

}  // namespace bingrasp
