// The one atomic file write: a temporary name beside the target, written whole, renamed into
// place. Readers see the old file or the new one, never a part (temporaries of dead runs are
// recognised and removed by formats/dataset_lock.h).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace bingrasp {

// A unique temporary name next to `path`: "<path>.tmp-<pid>-<n>@<host><suffix>".
std::string TemporaryPathFor(const std::string& path, const std::string& suffix = "");

// Renames `tmp` to `path` (same folder, atomic); removes `tmp` and throws WorkError on failure.
void CommitTemporary(const std::string& tmp, const std::string& path);

// Writes `size` bytes to a temporary beside `path` with plain POSIX calls and renames it to
// `path`. On any failure (full disk, file size limit, I/O error, folder not writable) the
// temporary is removed and WorkError says which file and why (strerror).
void WriteFileAtomic(const std::string& path, const void* data, size_t size);
inline void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  WriteFileAtomic(path, bytes.data(), bytes.size());
}

// Output folders written whole (an export, reproject's image folder): files go into a staging
// folder "<target>.tmp-<pid>-<n>@<host>" beside `target`, which is renamed onto `target` only
// once complete. CreateStagingFolder first removes the staging folders of `target` that dead
// runs of this host left (their paths are appended to `removed`), then creates a new empty one.
// Throws WorkError naming the folder if it cannot.
std::string CreateStagingFolder(const std::string& target,
                                std::vector<std::string>* removed = nullptr);
// Renames the finished `staging` onto `target`. An existing `target` is moved aside to a
// temporary name first and removed after, so readers see the old folder or the new one.
void CommitStagingFolder(const std::string& staging, const std::string& target);

}  // namespace bingrasp
