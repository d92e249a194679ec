// Glue shared by the command-line tools.
#pragma once

#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace bingrasp {

// Parses a CLI11 command line. Returns true to go on; false when the tool should stop now
// with *exit_code: 0 after --help, kExitBadInput (2) after a usage error (message printed).
bool ParseArgs(CLI::App& app, int argc, char** argv, int* exit_code);

// Runs a tool body and maps exceptions to exit codes and one clear message on stderr:
// InputError -> 2 ("bingrasp-X: error: ..."), WorkError and others -> 1.
int RunTool(const std::string& tool_name, const std::function<int()>& body);

// Default sample files (samples/gen.yaml, samples/objects.yaml, samples/gripper.yaml):
// found next to the installed binary's source tree (compiled-in path) or $BINGRASP_SAMPLES.
std::string DefaultSamplePath(const std::string& file_name);

// Number of worker threads for --jobs 0 (= all cores).
int ResolveJobs(int jobs);

// "42s", "3m07s", "2h05m" ("?" for negative or absurd values).
std::string FormatDuration(double seconds);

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
