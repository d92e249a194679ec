#include "reproject/batch.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <thread>

#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/error.h"

namespace bingrasp {

namespace fs = std::filesystem;

namespace {

bool IsLabelMe(const fs::path& p) {
  if (p.extension() != ".json") return false;
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, false);
  return !j.is_discarded() && j.is_object() && j.contains("shapes");
}

// Figures of a finished capture from its report.json.
void ReadSummary(const std::string& report_path, BatchCapture* c) {
  std::ifstream in(report_path, std::ios::binary);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("summary")) {
    throw WorkError(report_path + ": unreadable report of a finished capture");
  }
  const nlohmann::json& s = j["summary"];
  c->frames = s.value("frames", 0);
  c->targets = s.value("target_frames", 0);
  c->mean_coverage = s.value("mean_coverage_share", 0.0);
  c->mean_agreement = s.value("mean_depth_agreement_share", 0.0);
  c->mean_labelled = s.value("mean_labelled_share", 0.0);
  c->accepted = s.value("refinement_accepted", 0);
  c->rejected = s.value("refinement_rejected", 0);
  c->warnings = s.value("warnings", 0);
  c->seconds = j.value("seconds_total", 0.0);
}

}  // namespace

std::vector<std::string> FindCaptureLabels(const std::string& dir) {
  std::vector<std::string> labels;
  for (const fs::path& d : {fs::path(dir), fs::path(dir) / "labels"}) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d)) {
      if (e.is_regular_file() && IsLabelMe(e.path())) labels.push_back(e.path().string());
    }
  }
  std::sort(labels.begin(), labels.end());
  return labels;
}

std::vector<BatchCapture> RunBatch(const BatchOptions& o, std::ostream& table) {
  std::error_code ec;
  if (!fs::exists(o.captures_dir, ec))
    throw InputError(o.captures_dir + ": --batch folder does not exist");
  if (!fs::is_directory(o.captures_dir, ec))
    throw InputError(o.captures_dir + ": --batch expects a folder of capture folders, got a file");
  if (o.out_dir.empty()) throw InputError("--out DIR is required with --batch");
  if (fs::exists(o.out_dir, ec) && !fs::is_directory(o.out_dir, ec))
    throw InputError(o.out_dir + ": --out exists and is a file, expected a folder");
  if (fs::exists(o.out_dir, ec) && !fs::is_empty(o.out_dir, ec) && !o.resume && !o.base.overwrite) {
    throw InputError(o.out_dir +
                     ": output folder exists and is not empty (use --resume to skip "
                     "finished captures, or --overwrite)");
  }
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> labels;
  for (const auto& e : fs::directory_iterator(o.captures_dir)) {
    if (!e.is_directory()) continue;
    std::vector<std::string> l = FindCaptureLabels(e.path().string());
    if (l.empty()) continue;
    names.push_back(e.path().filename().string());
    labels.push_back(std::move(l));
  }
  // Sorted by name (labels follow).
  std::vector<size_t> idx(names.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return names[a] < names[b]; });
  if (idx.empty()) {
    throw InputError(o.captures_dir +
                     ": no capture folder holds a hand label (a LabelMe .json beside the frames "
                     "or in labels/)");
  }
  fs::create_directories(o.out_dir, ec);
  if (ec) throw InputError(o.out_dir + ": cannot create the output folder (" + ec.message() + ")");
  std::vector<BatchCapture> results(idx.size());
  const int jobs = std::max(1, std::min<int>(ResolveJobs(o.jobs), static_cast<int>(idx.size())));
  std::atomic<size_t> next{0};
  std::mutex mu;
  auto worker = [&]() {
    for (size_t k = next++; k < idx.size(); k = next++) {
      BatchCapture& c = results[k];
      c.name = names[idx[k]];
      const std::string out = (fs::path(o.out_dir) / c.name).string();
      const auto t0 = std::chrono::steady_clock::now();
      try {
        if (o.resume && fs::exists(fs::path(out) / "report.json")) {
          ReadSummary((fs::path(out) / "report.json").string(), &c);
          c.status = "resumed";
          continue;
        }
        ReprojectOptions ro = o.base;
        ro.capture_dir = (fs::path(o.captures_dir) / c.name).string();
        ro.label_specs = labels[idx[k]];
        ro.out_dir = out;
        ro.report_path.clear();
        ro.hdf5_path.clear();
        ro.overwrite = true;  // a folder without report.json is an unfinished capture
        ro.jobs = std::max(1, ResolveJobs(o.jobs) / jobs);
        const ReprojectReport r = RunReproject(ro);
        ReadSummary((fs::path(out) / "report.json").string(), &c);
        c.status = "ok";
      } catch (const std::exception& e) {
        c.status = "failed";
        c.error = e.what();
      }
      c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
  };
  std::vector<std::thread> pool;
  for (int j = 1; j < jobs; ++j) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  std::ostringstream txt;
  char line[512];
  std::snprintf(line, sizeof line, "%-24s %-8s %6s %7s %7s %7s %5s %5s %5s  %s\n", "capture",
                "status", "frames", "cover", "agree", "label", "acc", "rej", "warn", "error");
  txt << line;
  nlohmann::json j;
  j["tool"] = "bingrasp-reproject --batch";
  j["captures_dir"] = o.captures_dir;
  nlohmann::json list = nlohmann::json::array();
  int failed = 0;
  for (const BatchCapture& c : results) {
    failed += c.status == "failed";
    std::snprintf(line, sizeof line, "%-24s %-8s %6d %6.1f%% %6.1f%% %6.1f%% %5d %5d %5d  %s\n",
                  c.name.c_str(), c.status.c_str(), c.frames, 100 * c.mean_coverage,
                  100 * c.mean_agreement, 100 * c.mean_labelled, c.accepted, c.rejected, c.warnings,
                  c.error.c_str());
    txt << line;
    list.push_back({{"capture", c.name},
                    {"status", c.status},
                    {"error", c.error},
                    {"frames", c.frames},
                    {"target_frames", c.targets},
                    {"mean_coverage_share", c.mean_coverage},
                    {"mean_depth_agreement_share", c.mean_agreement},
                    {"mean_labelled_share", c.mean_labelled},
                    {"refinement_accepted", c.accepted},
                    {"refinement_rejected", c.rejected},
                    {"warnings", c.warnings},
                    {"seconds", c.seconds}});
  }
  std::snprintf(line, sizeof line, "%zu captures, %d failed\n", results.size(), failed);
  txt << line;
  j["captures"] = list;
  j["failed"] = failed;
  WriteFileAtomic((fs::path(o.out_dir) / "summary.json").string(), j.dump(2) + "\n");
  WriteFileAtomic((fs::path(o.out_dir) / "summary.txt").string(), txt.str());
  table << txt.str();
  return results;
}

}  // namespace bingrasp
