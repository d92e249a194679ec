// Shared by the libFuzzer harnesses: the input goes into a file (every reader takes a path),
// and the only exceptions a reader may throw are InputError (bad input, exit 2) and
// WorkError (exit 1). Anything else escaping a reader is a bug: the harness aborts so the
// fuzzer keeps the input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "formats/error.h"

namespace bingrasp {
namespace fuzz {

// A private folder for this process's input files, removed at exit.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("bingrasp-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

inline std::string WriteInput(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = (ScratchDir() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Runs `body`; InputError and WorkError are expected outcomes, anything else aborts.
template <typename F>
void Expect(const char* what, F&& body) {
  try {
    body();
  } catch (const InputError&) {
  } catch (const WorkError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: unexpected exception type: %s\n", what, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s: unexpected non-std exception\n", what);
    std::abort();
  }
}

// Aborts (so the fuzzer keeps the input) when an invariant of a successful read fails.
inline void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
  }
}

}  // namespace fuzz
}  // namespace bingrasp
