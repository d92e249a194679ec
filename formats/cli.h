// Glue shared by the command-line tools.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "formats/parallel.h"

namespace CLI {
class App;
}

namespace bingrasp {

// The one argument-parsing path of every bingrasp tool:
//   CLI::App app{...};  ToolArgs common;  AddToolArgs(app, &common);  ... add_option ...
//   int rc; if (!ParseArgs(app, argc, argv, &rc)) return rc;
// AddToolArgs adds --version and --set KEY=VALUE (repeatable; a config key such as
// annotate.stride, applied with the same strict checks as a config file).
struct ToolArgs {
  std::vector<std::string> sets;  // "key.path=value", in command-line order
};
void AddToolArgs(CLI::App& app, ToolArgs* args);

// Parses a CLI11 command line. Returns true to go on; false when the tool should stop now
// with *exit_code: 0 after --help/--version, kExitBadInput (2) after a usage error, printed
// as one line "TOOL: error: WHAT (see TOOL --help)".
bool ParseArgs(CLI::App& app, int argc, char** argv, int* exit_code);

// The --set assignments whose key starts with "prefix." (all when prefix is ""), with the
// prefix removed when `strip` is true.
std::vector<std::string> SetsUnder(const std::vector<std::string>& sets, const std::string& prefix,
                                   bool strip);
// Refuses (InputError) any --set whose key does not start with one of `prefixes`.
void CheckSetPrefixes(const std::vector<std::string>& sets,
                      const std::vector<std::string>& prefixes, const std::string& what);

// Runs a tool body and maps exceptions to exit codes and one clear message on stderr:
// InputError -> 2 ("bingrasp-X: error: ..."), WorkError and others -> 1.
int RunTool(const std::string& tool_name, const std::function<int()>& body);

// Default sample files (samples/gen.yaml, samples/objects.yaml, samples/gripper.yaml):
// found next to the installed binary's source tree (compiled-in path) or $BINGRASP_SAMPLES.
std::string DefaultSamplePath(const std::string& file_name);

// Number of worker threads for --jobs (0 = all cores): formats/parallel.h ResolveThreads.
inline int ResolveJobs(int jobs) { return ResolveThreads(jobs); }

// "42s", "3m07s", "2h05m" ("?" for negative or absurd values).
std::string FormatDuration(double seconds);

// Resident set size of this process now, in MiB (/proc/self/statm; 0 where unavailable).
double ResidentMiB();

// A progress line on stderr, redrawn in place, shown only when stderr is a terminal.
class ProgressLine {
 public:
  ProgressLine(std::string what, long long total);
  void Update(long long done, const std::string& extra = "");  // thread-safe
  void Finish();

 private:
  std::string what_;
  long long total_;
  double start_s_;
  bool enabled_;
};

}  // namespace bingrasp
