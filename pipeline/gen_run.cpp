// The scene-writing phase of bingrasp-gen (see pipeline.h, RunScenes): which scenes this
// run makes, sharing the folder with other runs (locks), resuming, logging, dataset.json.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/dataset.h"
#include "formats/dataset_lock.h"
#include "formats/dataset_merge.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/scene_io.h"
#include "gen/physics.h"
#include "pipeline/pipeline.h"

namespace bingrasp {

namespace fs = std::filesystem;

namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Progress for people and for cluster logs: a redrawn line on a terminal; otherwise one
// plain line per finished scene on stderr; always those lines in --log-file.
class RunLog {
 public:
  RunLog(const GenCommand& command, int64_t total)
      : quiet_(command.quiet), tty_(isatty(2) != 0), progress_("scenes", total) {
    if (!command.log_file.empty()) {
      file_ = std::fopen(command.log_file.c_str(), "a");
      if (!file_)
        throw InputError("--log-file " + command.log_file + ": cannot open for appending");
    }
  }
  ~RunLog() {
    if (file_) std::fclose(file_);
  }
  // One line, to the log file and (unless quiet, or on a terminal where progress shows) stderr.
  void Line(const std::string& text, bool also_on_terminal = false) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (file_) {
      std::fprintf(file_, "%s\n", text.c_str());
      std::fflush(file_);
    }
    if (quiet_ || (tty_ && !also_on_terminal)) return;
    if (tty_) std::fprintf(stderr, "\r\033[K");
    std::fprintf(stderr, "%s\n", text.c_str());
    std::fflush(stderr);
  }
  void Progress(long long done, const std::string& extra) {
    if (!quiet_) progress_.Update(done, extra);
  }
  void Finish() { progress_.Finish(); }

 private:
  bool quiet_;
  bool tty_;
  FILE* file_ = nullptr;
  std::mutex mutex_;
  ProgressLine progress_;
};

// True if `path` is a whole scene of this dataset (same seed, index, config and manifest).
// A file that does not open is false (it is remade); a file of another dataset is bad input.
bool SceneIsDone(const std::string& path, const GenContext& context, int64_t index) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return false;
  SceneRecord s;
  try {
    SceneReadOptions meta;
    meta.images = false;
    s = ReadScene(path, meta);
  } catch (const InputError&) {
    return false;
  }
  if (s.seed != context.config.dataset.seed || s.scene_index != index ||
      s.config_yaml != context.config_yaml ||
      (!s.manifest_sha256.empty() && s.manifest_sha256 != context.manifest_sha256)) {
    throw InputError(path + " belongs to another dataset (seed " + std::to_string(s.seed) +
                     ", scene_index " + std::to_string(s.scene_index) +
                     (s.config_yaml != context.config_yaml ? ", another config" : "") +
                     "); use another --out, or --overwrite to replace it");
  }
  return true;
}

void WriteFailedMarker(const fs::path& path, const std::string& what) {
  const std::string tmp = TemporaryPathFor(path.string());
  {
    std::ofstream out(tmp, std::ios::binary);
    out << what << "\n";
  }
  CommitTemporary(tmp, path.string());
}

// Prepares --out for this run: creates it, takes the writers' lock (shared with other gen
// runs) and records the run in dataset.json. Refuses (exit 2) a folder of another dataset
// and, without a scene range or --resume, any non-empty folder.
void PrepareOut(const GenCommand& command, const GenContext& context, const SceneRange& range,
                DatasetLock** lock_out, std::unique_ptr<DatasetLock>* lock_holder) {
  const fs::path out(command.out_dir);
  std::error_code ec;
  fs::create_directories(out / "scenes", ec);
  if (ec) throw WorkError("cannot create " + (out / "scenes").string() + ": " + ec.message());
  auto lock = std::make_unique<DatasetLock>(out.string());
  const std::string busy = "--out " + command.out_dir + " is being ";
  if (command.overwrite) {
    if (!lock->TryLock(DatasetLock::kWriters, true)) {
      throw InputError(busy +
                       "written or re-labelled by another run; --overwrite would destroy "
                       "its work (wait for it, or use another --out)");
    }
    // Old scene files of another run must not pass as part of this dataset.
    fs::remove(out / "dataset.json", ec);
    fs::remove(out / ".bingrasp-plan.json", ec);
    for (const auto& entry : fs::directory_iterator(out / "scenes", ec)) {
      const std::string ext = entry.path().extension().string();
      if (ext == ".h5" || ext == ".failed" || ext == ".png") fs::remove(entry.path(), ec);
    }
  }
  // Shared with other gen runs; a re-labelling bingrasp-annotate holds it exclusively.
  if (!lock->TryLock(DatasetLock::kWriters, false)) {
    throw InputError(busy + "re-labelled by bingrasp-annotate; wait for it to finish");
  }
  const bool sharing = command.resume || command.range_given;
  if (!sharing) {
    // A plain run needs a new folder; checked under the dataset.json lock so two plain runs
    // started together cannot both pass.
    lock->Lock(DatasetLock::kManifest, true);
    bool empty =
        !fs::exists(out / "dataset.json", ec) && !fs::exists(out / ".bingrasp-plan.json", ec);
    for (const auto& entry : fs::directory_iterator(out / "scenes", ec)) {
      if (entry.path().extension() == ".h5") empty = false;
    }
    lock->Unlock(DatasetLock::kManifest);
    if (!empty) {
      const bool live = !lock->TryLock(DatasetLock::kWriters, true);
      if (!live) lock->TryLock(DatasetLock::kWriters, false);  // back to shared
      throw InputError("--out " + command.out_dir + " exists and is not empty" +
                       (live ? " and another bingrasp-gen is writing into it now" : "") +
                       " (give --resume to finish its scenes, --scenes A:B or --shard I/N to "
                       "add a range, --overwrite to replace them)");
    }
  }
  RunProvenance run;
  run.seed = context.config.dataset.seed;
  run.config_yaml = context.config_yaml;
  if (context.labels) {
    ConfigWriter gripper_writer;
    context.labels->gripper.Write(&gripper_writer);
    run.gripper_yaml = gripper_writer.Text();
  }
  run.manifest_path = context.manifest_path;
  run.gripper_path = context.labels ? context.gripper_path : "";
  run.planned = {range.begin, range.end};
  JoinDataset(out.string(), run);
  *lock_out = lock.get();
  *lock_holder = std::move(lock);
}

struct RunTally {
  int64_t made = 0, skipped_done = 0, skipped_busy = 0, failed = 0, views = 0, settled = 0;
  double max_penetration_m = 0.0, max_float_m = 0.0, sim_time_s = 0.0;
};

}  // namespace

int RunScenes(const GenCommand& command, GenContext& context, const SceneRange& range,
              StageTimes* times, double run_start_s) {
  const fs::path out(command.out_dir);
  DatasetLock* lock = nullptr;
  std::unique_ptr<DatasetLock> lock_holder;
  PrepareOut(command, context, range, &lock, &lock_holder);
  const std::string scenes_dir = (out / "scenes").string();
  RemoveDeadTemporaries(scenes_dir);

  // The heaviest scenes (most objects; ties in index order) start first, so the last to start
  // are the lightest and the run's end leaves cores idle the least (longest processing time
  // first). Scene files do not depend on the order.
  // The ETA counts the objects left (+ 1 per scene) at the rate they are being made, so
  // that it does not read high while the heavy scenes go first.
  std::vector<int64_t> indices = range.Indices();
  std::vector<int64_t> weights(indices.size());
  int64_t total_weight = 0;
  {
    std::vector<std::pair<int, int64_t>> by_weight;
    by_weight.reserve(indices.size());
    for (int64_t i : indices) {
      by_weight.emplace_back(
          -SceneObjectCount(context.config.objects, context.config.dataset.seed, i), i);
    }
    std::sort(by_weight.begin(), by_weight.end());
    for (size_t k = 0; k < indices.size(); ++k) {
      indices[k] = by_weight[k].second;
      weights[k] = 1 - by_weight[k].first;
      total_weight += weights[k];
    }
  }
  const auto num = static_cast<int64_t>(indices.size());
  const int jobs = ResolveJobs(context.config.dataset.jobs);
  const int threads = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(jobs, num)));
  // A view renders and labels on one thread while every worker has a scene, and on one more
  // for each worker with none left (the end of a run, or fewer scenes than jobs), so that
  // no core idles at the end (12 sample scenes on 2 cores: 58.0 s, against 60.1 s with two
  // threads per scene throughout, whose extra threads contend for the cores). Results do not
  // depend on thread counts.
  context.threads_per_scene = jobs;
  std::atomic<int> idle_workers{jobs - threads};
  context.idle_workers = &idle_workers;
  struct Unset {
    GenContext& c;
    ~Unset() { c.idle_workers = nullptr; }
  } unset{context};

  RunLog log(command, num);
  log.Line("bingrasp-gen: " + range.Describe() + " (" + std::to_string(num) + " scenes) into " +
           out.string() + " on " + std::to_string(threads) + " worker(s), pid " +
           std::to_string(getpid()) + " on " + HostName());
  std::atomic<int64_t> next{0};
  std::mutex mutex;  // guards tally and times
  RunTally tally;
  int64_t finished = 0;
  int64_t made_weight = 0, done_weight = 0;  // of the scenes made; of all no longer pending
  const double loop_start_s = NowS();
  std::exception_ptr error;
  auto make_one = [&](int64_t k) {
    const int64_t scene_index = indices[k];
    // Another live run making this scene holds its lock: leave it to that run.
    if (!lock->TryLock(DatasetLock::SceneSlot(scene_index), true)) {
      std::lock_guard<std::mutex> guard(mutex);
      ++tally.skipped_busy;
      done_weight += weights[k];
      return;
    }
    ScopedSlot hold(lock, DatasetLock::SceneSlot(scene_index));
    const fs::path scene_path = out / SceneFileName(scene_index);
    const std::string stem = scene_path.stem().string();
    RemoveTemporariesOf(scenes_dir, stem);  // we hold the lock: their writers are dead
    if (SceneIsDone(scene_path.string(), context, scene_index)) {
      std::lock_guard<std::mutex> guard(mutex);
      ++tally.skipped_done;
      done_weight += weights[k];
      return;
    }
    const fs::path marker = out / FailedMarkerName(scene_index);
    std::error_code ec;
    fs::remove(marker, ec);  // a failed scene is retried by the next run
    const double s0 = NowS();
    StageTimes local;
    SceneRecord scene;
    try {
      scene = ProcessScene(context, scene_index, &local);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      // Policy: a scene that cannot be made is recorded (scenes/scene_XXXXXX.failed, listed
      // in dataset.json's failed_scenes), the run goes on and exits 1; --resume retries it.
      WriteFailedMarker(marker, e.what());
      log.Line("bingrasp-gen: scene " + std::to_string(scene_index) + " FAILED: " + e.what(), true);
      std::lock_guard<std::mutex> guard(mutex);
      ++tally.failed;
      done_weight += weights[k];
      return;
    }
    double w0 = NowS();
    // Compression on one thread while every worker has a scene; with the cores of those with
    // none left too.
    SceneWriteOptions write_options;
    write_options.deflate_level = context.config.dataset.deflate_level;
    write_options.compression_threads = context.ThreadsNow();
    WriteScene(scene_path.string(), scene, write_options);
    local.write_s = NowS() - w0;
    if (command.preview) {
      w0 = NowS();
      WriteScenePreviews(scene, (scene_path.parent_path() / stem).string(),
                         context.labels ? &context.labels->gripper : nullptr);
      local.preview_s = NowS() - w0;
    }
    std::lock_guard<std::mutex> guard(mutex);
    times->Add(local);
    ++tally.made;
    tally.views += static_cast<int64_t>(scene.views.size());
    tally.settled += scene.physics.settled ? 1 : 0;
    tally.max_penetration_m = std::max(tally.max_penetration_m, scene.physics.max_penetration_m);
    tally.max_float_m = std::max(tally.max_float_m, scene.physics.max_float_m);
    tally.sim_time_s += scene.physics.simulated_time_s;
    ++finished;
    made_weight += weights[k];
    done_weight += weights[k];
    const double elapsed_s = NowS() - loop_start_s;
    const double rate = elapsed_s > 0 ? tally.made / elapsed_s : 0.0;
    const double weight_rate = elapsed_s > 0 ? made_weight / elapsed_s : 0.0;
    const int64_t left = num - finished - tally.skipped_done - tally.skipped_busy - tally.failed;
    char line[256];
    std::snprintf(
        line, sizeof(line),
        "bingrasp-gen: scene %lld: %zu objects, %s, %.1f s; %lld/%lld done, "
        "%.3f scenes/s, ETA %s, RSS %.0f MiB",
        static_cast<long long>(scene_index), scene.objects.size(),
        scene.physics.settled ? "settled" : "NOT settled", NowS() - s0,
        static_cast<long long>(num - left), static_cast<long long>(num), rate,
        weight_rate > 0 ? FormatDuration((total_weight - done_weight) / weight_rate).c_str() : "?",
        ResidentMiB());
    log.Line(line);
    char extra[96];
    std::snprintf(extra, sizeof(extra), "%lld settled, %.1f views/s",
                  static_cast<long long>(tally.settled),
                  elapsed_s > 0 ? tally.views / elapsed_s : 0.0);
    log.Progress(num - left, extra);
  };
  auto worker = [&]() {
    try {
      for (int64_t k = next++; k < num; k = next++) make_one(k);
    } catch (...) {
      std::lock_guard<std::mutex> guard(mutex);
      if (!error) error = std::current_exception();
      next = num;
    }
    ++idle_workers;  // no scene left for this worker: its core helps the others
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  log.Finish();
  if (error) {
    // The last line says what the folder holds: dataset.json is rebuilt for finished runs only.
    const std::string note = "; dataset.json not rebuilt: " + std::to_string(tally.made) + " of " +
                             std::to_string(num) + " scene file(s) complete in " + scenes_dir +
                             " (dataset.json lists the run as incomplete)";
    try {
      std::rethrow_exception(error);
    } catch (const InputError& e) {
      throw InputError(e.what() + note);
    } catch (const std::exception& e) {
      throw WorkError(e.what() + note);
    }
  }

  MergeReport report;
  if (command.merge) report = MergeDataset(out.string());
  const double wall_s = NowS() - run_start_s;
  char summary[512];
  std::snprintf(summary, sizeof(summary),
                "bingrasp-gen: made %lld scenes, %lld views (%lld settled) in %s; skipped %lld "
                "already made, %lld being made by another run; %lld failed; render meshes: max "
                "penetration %.2f mm, max float %.2f mm; %.1f s",
                static_cast<long long>(tally.made), static_cast<long long>(tally.views),
                static_cast<long long>(tally.settled), out.string().c_str(),
                static_cast<long long>(tally.skipped_done),
                static_cast<long long>(tally.skipped_busy), static_cast<long long>(tally.failed),
                tally.max_penetration_m * 1e3, tally.max_float_m * 1e3, wall_s);
  log.Line(summary, true);
  if (command.merge) {
    log.Line("bingrasp-gen: dataset.json: " + std::to_string(report.scenes) + " scenes, " +
                 (report.complete
                      ? std::string("complete")
                      : std::to_string(report.missing.size()) + " planned scene(s) still missing"),
             true);
  } else {
    log.Line("bingrasp-gen: dataset.json not rebuilt (--no-merge): run bingrasp-dataset merge " +
                 out.string(),
             true);
  }
  if (command.profile)
    PrintProfile(context, *times, threads, tally.made, tally.views, tally.sim_time_s, wall_s);
  if (tally.failed > 0) {
    throw WorkError(
        std::to_string(tally.failed) +
        " scene(s) failed (listed in dataset.json failed_scenes); --resume retries them");
  }
  return kExitOk;
}

int DryRun(const GenCommand& command, GenContext& context, const SceneRange& range,
           double run_start_s) {
  const std::vector<int64_t> indices = range.Indices();
  const auto num = static_cast<int64_t>(indices.size());
  const int64_t views = num * context.config.camera.views;
  std::printf("# resolved config (scene files carry exactly this text)\n%s",
              context.config_yaml.c_str());
  std::printf("# plan: %s: %lld scenes, %lld views, into %s\n", range.Describe().c_str(),
              static_cast<long long>(num), static_cast<long long>(views), command.out_dir.c_str());
  std::printf("# inputs valid: config, manifest (%zu objects, sha256 %s)%s (%.1f s to load)\n",
              context.assets.assets.size(), context.manifest_sha256.c_str(),
              context.labels ? (", gripper " + context.gripper_path).c_str() : "",
              NowS() - run_start_s);
  if (num == 0) return kExitOk;
  // One-scene probe on one core, written to a temporary file to measure its size.
  context.threads_per_scene = 1;
  const double t0 = NowS();
  const SceneRecord scene = ProcessScene(context, indices.front());
  const fs::path probe =
      fs::temp_directory_path() / ("bingrasp-dry-run-" + std::to_string(getpid()) + ".h5");
  SceneWriteOptions write_options;
  write_options.deflate_level = context.config.dataset.deflate_level;
  WriteScene(probe.string(), scene, write_options);
  const double scene_s = NowS() - t0;
  std::error_code ec;
  const double bytes = static_cast<double>(fs::file_size(probe, ec));
  fs::remove(probe, ec);
  const int workers =
      static_cast<int>(std::min<int64_t>(ResolveJobs(context.config.dataset.jobs), num));
  std::printf("# probe: scene %lld took %.2f s on one core, %.2f MB (%.2f MB per view)\n",
              static_cast<long long>(indices.front()), scene_s, bytes / 1e6,
              scene.views.empty() ? 0.0 : bytes / 1e6 / scene.views.size());
  std::printf("# estimate: %s on %d worker(s), %.2f GB on disk\n",
              FormatDuration(scene_s * num / std::max(1, workers)).c_str(), workers,
              bytes * num / 1e9);
  return kExitOk;
}

}  // namespace bingrasp
