// Locks and temporary files of a dataset folder shared by several writers (gen runs on
// disjoint or overlapping scene ranges, cluster tasks, annotate).
//
// One lock file, DIR/.bingrasp.lock, carries byte-range locks (Linux open-file-description
// locks: owned by one open file, released by the kernel when it is closed or its process
// dies, so a killed run never leaves a lock behind). They work on local disks and NFSv4.
//   byte 0       "writers": every gen run holds it shared while it writes; in-place
//                annotate takes it exclusive, so it never relabels a dataset being written.
//   byte 1       dataset.json: exclusive while it is read, merged and rewritten.
//   byte 16 + i  scene i: exclusive while scene i is being made; a second run skips it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bingrasp {

class DatasetLock {
 public:
  static constexpr int64_t kWriters = 0;
  static constexpr int64_t kManifest = 1;
  static int64_t SceneSlot(int64_t scene_index) { return 16 + scene_index; }

  // Opens (creating if needed) DIR/.bingrasp.lock. Throws WorkError when it cannot.
  explicit DatasetLock(const std::string& dataset_dir);
  ~DatasetLock();
  DatasetLock(const DatasetLock&) = delete;
  DatasetLock& operator=(const DatasetLock&) = delete;

  // Takes the lock on `slot` if free now; false if another open file holds a conflicting one.
  bool TryLock(int64_t slot, bool exclusive);
  // Waits for the lock on `slot`.
  void Lock(int64_t slot, bool exclusive);
  void Unlock(int64_t slot);

 private:
  bool Apply(int64_t slot, short type, bool wait);
  std::string path_;
  int fd_ = -1;
};

// Holds one slot of a DatasetLock for a scope.
class ScopedSlot {
 public:
  ScopedSlot(DatasetLock* lock, int64_t slot) : lock_(lock), slot_(slot) {}
  ~ScopedSlot() {
    if (lock_) lock_->Unlock(slot_);
  }
  ScopedSlot(const ScopedSlot&) = delete;
  ScopedSlot& operator=(const ScopedSlot&) = delete;

 private:
  DatasetLock* lock_;
  int64_t slot_;
};

// This machine's short host name (as written into temporary file names).
std::string HostName();

// A temporary file name made by TemporaryPathFor: "<target>.tmp-<pid>-<n>@<host><suffix>".
struct TemporaryName {
  std::string target;  // the file it would have become (suffix not included)
  long long pid = 0;
  std::string host;
};
// Parses a file name (no folder); false if it is not a bingrasp temporary.
bool ParseTemporaryName(const std::string& file_name, TemporaryName* out);
// True if `pid` is a live process on this machine.
bool ProcessAlive(long long pid);

// Removes the temporaries (files or staging folders) in `folder` whose writer is dead: made on
// this host by a process that no longer runs; with `target_name`, only those that would have
// become that file or folder. Temporaries of live runs and of other hosts stay (the caller
// removes those of a scene it holds the lock of). Returns the removed paths.
std::vector<std::string> RemoveDeadTemporaries(const std::string& folder,
                                               const std::string& target_name = "");
// Removes every temporary in `folder` that would become a file of scene `scene_stem`
// ("scene_000042": the .h5 and its previews); the caller holds that scene's lock, so their
// writers, on any host, are dead. Returns the removed paths.
std::vector<std::string> RemoveTemporariesOf(const std::string& folder,
                                             const std::string& scene_stem);

}  // namespace bingrasp
