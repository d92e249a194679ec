// The one atomic file write: a temporary name beside the target, written whole, renamed into
// place. Readers see the old file or the new one, never a part (temporaries of dead runs are
// recognised and removed by formats/dataset_lock.h).
#pragma once

#include <cstddef>
#include <string>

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

}  // namespace bingrasp
