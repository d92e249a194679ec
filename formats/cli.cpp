#include "formats/cli.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include "formats/error.h"
#include "formats/scene.h"

#ifndef BINGRASP_SOURCE_DIR
#define BINGRASP_SOURCE_DIR "."
#endif

namespace bingrasp {

void AddToolArgs(CLI::App& app, ToolArgs* args) {
  app.set_version_flag(
      "--version", std::string("bingrasp ") + BingraspVersion() + " (git " + BingraspGitSha() + ")",
      "print the version and exit");
  app.add_option("--set", args->sets,
                 "override one config key, KEY=VALUE (YAML value), e.g. --set annotate.stride=2; "
                 "repeatable; unknown keys and bad values are refused")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false)  // one KEY=VALUE per --set: positionals stay positionals
      ->take_all();
}

bool ParseArgs(CLI::App& app, int argc, char** argv, int* exit_code) {
  std::string tool = argc > 0 ? std::string(argv[0]) : std::string("bingrasp");
  const size_t slash = tool.find_last_of('/');
  if (slash != std::string::npos) tool = tool.substr(slash + 1);
  try {
    app.parse(argc, argv);
    return true;
  } catch (const CLI::CallForHelp& e) {
    *exit_code = app.exit(e) == 0 ? kExitOk : kExitBadInput;
  } catch (const CLI::CallForAllHelp& e) {
    *exit_code = app.exit(e) == 0 ? kExitOk : kExitBadInput;
  } catch (const CLI::CallForVersion& e) {
    *exit_code = app.exit(e) == 0 ? kExitOk : kExitBadInput;
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    for (char& c : what) {
      if (c == '\n') c = ' ';
    }
    while (!what.empty() && what.back() == ' ') what.pop_back();
    std::cerr << tool << ": error: " << what << " (see " << tool << " --help)" << std::endl;
    *exit_code = kExitBadInput;
  }
  return false;
}

std::vector<std::string> SetsUnder(const std::vector<std::string>& sets, const std::string& prefix,
                                   bool strip) {
  std::vector<std::string> out;
  for (const std::string& s : sets) {
    if (prefix.empty()) {
      out.push_back(s);
    } else if (s.rfind(prefix + ".", 0) == 0) {
      out.push_back(strip ? s.substr(prefix.size() + 1) : s);
    }
  }
  return out;
}

void CheckSetPrefixes(const std::vector<std::string>& sets,
                      const std::vector<std::string>& prefixes, const std::string& what) {
  for (const std::string& s : sets) {
    bool ok = false;
    for (const std::string& p : prefixes) ok = ok || s.rfind(p + ".", 0) == 0;
    if (!ok) throw InputError("--set " + s + ": unknown key (" + what + ")");
  }
}

int RunTool(const std::string& tool_name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << tool_name << ": error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const WorkError& e) {
    std::cerr << tool_name << ": failed: " << e.what() << std::endl;
    return kExitWorkFailure;
  } catch (const std::bad_alloc&) {
    std::cerr << tool_name << ": failed: out of memory" << std::endl;
    return kExitWorkFailure;
  } catch (const std::exception& e) {
    std::cerr << tool_name << ": failed: " << e.what() << std::endl;
    return kExitWorkFailure;
  }
}

std::string DefaultSamplePath(const std::string& file_name) {
  const char* env = std::getenv("BINGRASP_SAMPLES");
  std::string dir =
      (env && *env) ? std::string(env) : std::string(BINGRASP_SOURCE_DIR) + "/samples";
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + file_name;
}

namespace {

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::mutex& ProgressMutex() {
  static std::mutex m;
  return m;
}

}  // namespace

double ResidentMiB() {
  std::ifstream in("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (!(in >> pages_total >> pages_resident)) return 0.0;
  return pages_resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

std::string FormatDuration(double s) {
  char buf[32];
  if (s < 0 || s > 1e7) return "?";
  if (s < 60) {
    std::snprintf(buf, sizeof(buf), "%.0fs", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof(buf), "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%dh%02dm", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) / 60) % 60);
  }
  return buf;
}

ProgressLine::ProgressLine(std::string what, long long total)
    : what_(std::move(what)), total_(total), start_s_(NowSeconds()), enabled_(isatty(2) != 0) {}

void ProgressLine::Update(long long done, const std::string& extra) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(ProgressMutex());
  const double elapsed = NowSeconds() - start_s_;
  char buf[256];
  if (total_ > 0) {
    const double frac = static_cast<double>(done) / static_cast<double>(total_);
    const double eta = done > 0 ? elapsed * (1.0 - frac) / frac : -1.0;
    std::snprintf(buf, sizeof(buf), "\r%s %lld/%lld (%.0f%%) elapsed %s, left %s", what_.c_str(),
                  done, total_, 100.0 * frac, FormatDuration(elapsed).c_str(),
                  done > 0 ? FormatDuration(eta).c_str() : "?");
  } else {
    std::snprintf(buf, sizeof(buf), "\r%s %lld, elapsed %s", what_.c_str(), done,
                  FormatDuration(elapsed).c_str());
  }
  std::string line = buf;
  if (!extra.empty()) line += " " + extra;
  std::fprintf(stderr, "%s\033[K", line.c_str());
  std::fflush(stderr);
}

void ProgressLine::Finish() {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(ProgressMutex());
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
  enabled_ = false;
}

}  // namespace bingrasp
