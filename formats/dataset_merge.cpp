#include "formats/dataset_merge.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "formats/dataset_lock.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/mesh.h"
#include "formats/random.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace bingrasp {

namespace {

const char* const kPlanFile = ".bingrasp-plan.json";

int64_t ParseIndex(const std::string& text, const std::string& what, const std::string& whole) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError(what + " '" + whole + "': expected a non-negative integer, got '" + text +
                     "'");
  }
  errno = 0;
  const long long v = std::strtoll(text.c_str(), nullptr, 10);
  if (errno != 0 || v > 1000000000000LL) {
    throw InputError(what + " '" + whole + "': " + text + " is out of range (0 ... 10^12)");
  }
  return v;
}

std::string SlurpFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

// The index of "scene_000042.h5" / "scene_000042.failed", or -1.
int64_t IndexOfSceneFile(const std::string& name, const std::string& extension) {
  if (name.rfind("scene_", 0) != 0) return -1;
  if (name.size() <= 6 + extension.size()) return -1;
  if (name.compare(name.size() - extension.size(), extension.size(), extension) != 0) return -1;
  const std::string digits = name.substr(6, name.size() - 6 - extension.size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::strtoll(digits.c_str(), nullptr, 10);
}

// A path as recorded in dataset.json: relative to the dataset folder (so the folder and its
// inputs can move together), or "" for none.
std::string RelativeToDataset(const std::string& path, const std::string& dataset_dir) {
  if (path.empty()) return "";
  std::error_code ec;
  const fs::path abs = fs::weakly_canonical(fs::absolute(path), ec);
  const fs::path dir = fs::weakly_canonical(fs::absolute(dataset_dir), ec);
  const fs::path rel = abs.lexically_relative(dir);
  return rel.empty() ? abs.string() : rel.string();
}

ojson ParseExtra(const DatasetManifest& m) {
  if (m.json_extra.empty()) return ojson::object();
  return ojson::parse(m.json_extra);
}

// Union of [begin, end) ranges, sorted and coalesced.
std::vector<std::pair<int64_t, int64_t>> UnionRanges(std::vector<std::pair<int64_t, int64_t>> r) {
  std::sort(r.begin(), r.end());
  std::vector<std::pair<int64_t, int64_t>> out;
  for (const auto& x : r) {
    if (x.first >= x.second) continue;
    if (!out.empty() && x.first <= out.back().second) {
      out.back().second = std::max(out.back().second, x.second);
    } else {
      out.push_back(x);
    }
  }
  return out;
}

std::vector<std::pair<int64_t, int64_t>> PlannedOf(const ojson& extra) {
  std::vector<std::pair<int64_t, int64_t>> planned;
  if (extra.contains("planned_scenes") && extra["planned_scenes"].is_array()) {
    for (const auto& r : extra["planned_scenes"]) {
      if (r.is_array() && r.size() == 2)
        planned.emplace_back(r[0].get<int64_t>(), r[1].get<int64_t>());
    }
  }
  return planned;
}

ojson RangesJson(const std::vector<std::pair<int64_t, int64_t>>& ranges) {
  ojson a = ojson::array();
  for (const auto& r : ranges) a.push_back({r.first, r.second});
  return a;
}

// First differing line of two texts, for messages.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(sa, la));
    const bool gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return "";
    if (!ga || !gb || la != lb) {
      return "line " + std::to_string(line) + ": '" + (ga ? la : "<end>") + "' vs '" +
             (gb ? lb : "<end>") + "'";
    }
  }
}

}  // namespace

std::vector<int64_t> SceneRange::Indices() const {
  std::vector<int64_t> out;
  for (int64_t i = begin; i < end; ++i) {
    if (i % shard_count == shard_index) out.push_back(i);
  }
  return out;
}

std::string SceneRange::Describe() const {
  std::string s = "scenes " + std::to_string(begin) + ":" + std::to_string(end);
  if (shard_count > 1)
    s += ", shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count);
  return s;
}

SceneRange ParseSceneRange(const std::string& text) {
  SceneRange r;
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    r.end = ParseIndex(text, "--scenes", text);
    return r;
  }
  r.begin = ParseIndex(text.substr(0, colon), "--scenes", text);
  r.end = ParseIndex(text.substr(colon + 1), "--scenes", text);
  if (r.end < r.begin) {
    throw InputError("--scenes '" + text + "': the range A:B is half-open and needs A <= B");
  }
  return r;
}

void ParseShard(const std::string& text, SceneRange* range) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos) {
    throw InputError("--shard '" + text + "': expected I/N (task I of N, 0 <= I < N)");
  }
  const int64_t i = ParseIndex(text.substr(0, slash), "--shard", text);
  const int64_t n = ParseIndex(text.substr(slash + 1), "--shard", text);
  if (n < 1 || i >= n) {
    throw InputError("--shard '" + text + "': expected I/N with N >= 1 and 0 <= I < N");
  }
  range->shard_index = i;
  range->shard_count = n;
}

std::string FailedMarkerName(int64_t scene_index) {
  std::string name = SceneFileName(scene_index);
  return name.substr(0, name.size() - 3) + ".failed";
}

void JoinDataset(const std::string& dir, const RunProvenance& run) {
  DatasetLock lock(dir);
  lock.Lock(DatasetLock::kManifest, true);
  ScopedSlot hold(&lock, DatasetLock::kManifest);
  RemoveDeadTemporaries(dir);
  std::error_code ec;
  // The runs' plan (identity and planned ranges) lives in DIR/.bingrasp-plan.json, so a
  // dataset.json exists only once a run has finished and merged.
  const bool have_plan = fs::exists(fs::path(dir) / kPlanFile, ec);
  const std::string known = have_plan ? kPlanFile : "dataset.json";
  const fs::path json_path = fs::path(dir) / known;
  DatasetManifest m;
  ojson extra = ojson::object();
  if (fs::exists(json_path, ec)) {
    m = ReadDatasetManifest(dir, known);
    extra = ParseExtra(m);
    const std::string where = json_path.string() + " holds another dataset: ";
    const std::string hint = "; use another --out, or the same options as the runs that made it";
    if (m.seed != run.seed) {
      throw InputError(where + "seed " + std::to_string(m.seed) + ", this run has seed " +
                       std::to_string(run.seed) + hint);
    }
    if (m.config_yaml != run.config_yaml) {
      throw InputError(where + "its config differs from this run's (" +
                       FirstDifference(m.config_yaml, run.config_yaml) + ")" + hint);
    }
    if (m.gripper_yaml != run.gripper_yaml) {
      throw InputError(where + "it was labelled with another gripper (" +
                       FirstDifference(m.gripper_yaml, run.gripper_yaml) + ")" + hint);
    }
    const std::string sha = Sha256OfFile(run.manifest_path);
    if (extra.contains("objects_manifest_sha256") &&
        extra["objects_manifest_sha256"].get<std::string>() != sha) {
      throw InputError(where + "its object manifest had sha256 " +
                       extra["objects_manifest_sha256"].get<std::string>() + ", " +
                       run.manifest_path + " has " + sha + hint);
    }
  } else {
    // No dataset.json yet: the scene files present (if any) must be of this dataset.
    for (const auto& e : fs::directory_iterator(fs::path(dir) / "scenes", ec)) {
      if (IndexOfSceneFile(e.path().filename().string(), ".h5") < 0) continue;
      SceneReadOptions meta;
      meta.images = false;
      const SceneRecord s = ReadScene(e.path().string(), meta);
      if (s.seed != run.seed || s.config_yaml != run.config_yaml) {
        throw InputError(e.path().string() + " belongs to another dataset (seed " +
                         std::to_string(s.seed) +
                         (s.config_yaml != run.config_yaml ? ", another config)" : ")") +
                         "; use another --out or --overwrite");
      }
      break;
    }
    m.generator_version = BingraspVersion();
    m.git_sha = BingraspGitSha();
    m.seed = run.seed;
    m.config_yaml = run.config_yaml;
    m.gripper_yaml = run.gripper_yaml;
    m.objects_manifest = RelativeToDataset(run.manifest_path, dir);
    extra["objects_manifest_sha256"] = Sha256OfFile(run.manifest_path);
    if (!run.gripper_path.empty()) {
      extra["gripper_file"] = RelativeToDataset(run.gripper_path, dir);
      extra["gripper_file_sha256"] = Sha256OfFile(run.gripper_path);
    }
    extra["complete"] = false;
  }
  auto planned = PlannedOf(extra);
  planned.push_back(run.planned);
  extra["planned_scenes"] = RangesJson(UnionRanges(planned));
  m.json_extra = extra.dump();
  WriteDatasetManifest(dir, m, kPlanFile);
}

namespace {

struct ClassCounts {
  std::map<std::string, std::array<int64_t, 4>> by_label;  // background, success, failure, ignore
  void Add(const ViewRecord& v) {
    for (const char* name : {"suction", "finger"}) {
      const auto it = v.labels_u8.find(name);
      if (it == v.labels_u8.end()) continue;
      auto& c = by_label[name];
      for (uint8_t l : it->second.data) {
        const int k = l == kLabelBackground ? 0
                      : l == kLabelSuccess  ? 1
                      : l == kLabelFailure  ? 2
                                            : 3;
        ++c[k];
      }
    }
  }
  ojson Json() const {
    ojson j = ojson::object();
    for (const auto& [name, c] : by_label) {
      const double total = static_cast<double>(c[0] + c[1] + c[2] + c[3]);
      auto f = [&](int64_t n) { return total > 0 ? n / total : 0.0; };
      // c[k] counts the k-th grasp class (background, success, failure, ignore).
      const std::vector<LabelClass> classes = GraspLabelClasses();
      j[name] = ojson::object();
      for (int k = 0; k < 4; ++k) j[name][classes[k].name] = f(c[k]);
    }
    return j;
  }
};

}  // namespace

std::string DatasetIncompleteReason(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(fs::path(dir) / "dataset.json", ec)) {
    return "has no dataset.json: a bingrasp-gen run is still writing it, or died (finish it "
           "with bingrasp-gen --resume, or record what is there with bingrasp-dataset merge)";
  }
  const ojson extra = ParseExtra(ReadDatasetManifest(dir));
  if (!extra.contains("complete") || extra["complete"] != false) return "";
  std::string missing;
  int shown = 0;
  for (const auto& i : extra.value("missing_scenes", ojson::array())) {
    if (shown++ == 8) {
      missing += ", ...";
      break;
    }
    missing += (missing.empty() ? "" : ", ") + i.dump();
  }
  return "is not complete (its dataset.json says complete: false; missing scenes " + missing +
         "): finish it with bingrasp-gen --resume";
}

MergeReport MergeDataset(const std::string& dir, const MergeOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": no such dataset folder");
  DatasetLock lock(dir);
  lock.Lock(DatasetLock::kManifest, true);
  ScopedSlot hold(&lock, DatasetLock::kManifest);
  RemoveDeadTemporaries(dir);

  DatasetManifest m;
  ojson extra = ojson::object();
  const bool have_json = fs::exists(fs::path(dir) / "dataset.json", ec);
  const bool have_plan = fs::exists(fs::path(dir) / kPlanFile, ec);
  const bool had_json = have_json || have_plan;
  std::vector<std::pair<int64_t, int64_t>> plan_ranges;
  if (have_json) {
    m = ReadDatasetManifest(dir);
    extra = ParseExtra(m);
  }
  if (have_plan) {
    const DatasetManifest plan = ReadDatasetManifest(dir, kPlanFile);
    plan_ranges = PlannedOf(ParseExtra(plan));
    if (!have_json) {
      m = plan;
      extra = ParseExtra(plan);
    }
  }
  std::map<int64_t, std::string> files;  // index -> relative path
  std::set<int64_t> failed_markers;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "scenes", ec)) {
    const std::string name = e.path().filename().string();
    const int64_t i = IndexOfSceneFile(name, ".h5");
    if (i >= 0) files[i] = "scenes/" + name;
    const int64_t f = IndexOfSceneFile(name, ".failed");
    if (f >= 0) failed_markers.insert(f);
  }
  if (!had_json && files.empty()) {
    throw InputError(dir + ": holds neither dataset.json nor scene files (scenes/scene_*.h5)");
  }

  MergeReport report;
  ClassCounts classes;
  std::vector<int64_t> unsettled;
  int64_t settled = 0, objects = 0, spawned = 0, removed = 0;
  double max_penetration_m = 0.0, max_float_m = 0.0;
  bool first = true;
  std::string first_file;
  for (const auto& [index, rel] : files) {
    const std::string path = (fs::path(dir) / rel).string();
    SceneReadOptions read;
    read.images = options.class_fractions;
    read.labels_only = true;
    const SceneRecord s = ReadScene(path, read);
    if (s.scene_index != index) {
      throw InputError(path + ": holds scene_index " + std::to_string(s.scene_index) +
                       " but its name says " + std::to_string(index));
    }
    if (first && !had_json) {
      m.generator_version = s.generator_version;
      m.git_sha = s.git_sha;
      m.seed = s.seed;
      m.config_yaml = s.config_yaml;
    }
    const std::string against =
        first && !had_json ? path : (fs::path(dir) / "dataset.json").string();
    if (s.seed != m.seed || s.config_yaml != m.config_yaml) {
      throw InputError(
          dir + " mixes datasets: " + path + " has seed " + std::to_string(s.seed) +
          (s.config_yaml != m.config_yaml
               ? " and another config (" + FirstDifference(m.config_yaml, s.config_yaml) + ")"
               : "") +
          ", " + against + " has seed " + std::to_string(m.seed) +
          "; move the odd scene files out or regenerate them");
    }
    if (!s.manifest_sha256.empty()) {
      if (!extra.contains("objects_manifest_sha256"))
        extra["objects_manifest_sha256"] = s.manifest_sha256;
      if (extra["objects_manifest_sha256"].get<std::string>() != s.manifest_sha256) {
        throw InputError(dir + " mixes datasets: " + path +
                         " was made from an object manifest with sha256 " + s.manifest_sha256 +
                         ", the dataset's has " +
                         extra["objects_manifest_sha256"].get<std::string>());
      }
    }
    first = false;
    ++report.scenes;
    report.views += static_cast<int64_t>(s.views.size());
    settled += s.physics.settled ? 1 : 0;
    if (!s.physics.settled) unsettled.push_back(index);
    objects += static_cast<int64_t>(s.objects.size());
    spawned += s.physics.spawned_objects;
    removed += s.physics.removed_objects;
    max_penetration_m = std::max(max_penetration_m, s.physics.max_penetration_m);
    if (!std::isnan(s.physics.max_float_m))
      max_float_m = std::max(max_float_m, s.physics.max_float_m);
    for (const ViewRecord& v : s.views) classes.Add(v);
  }

  std::vector<std::pair<int64_t, int64_t>> planned = PlannedOf(extra);
  planned.insert(planned.end(), plan_ranges.begin(), plan_ranges.end());
  planned = UnionRanges(planned);
  if (planned.empty() && !files.empty())
    planned.push_back({files.begin()->first, files.rbegin()->first + 1});
  ojson failed = ojson::array();
  for (const auto& r : planned) {
    for (int64_t i = r.first; i < r.second; ++i) {
      if (files.count(i)) continue;
      report.missing.push_back(i);
      if (failed_markers.count(i)) {
        report.failed.push_back(i);
        std::string text = SlurpFile((fs::path(dir) / FailedMarkerName(i)).string());
        while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
        failed.push_back({{"index", i}, {"error", text}});
      }
    }
  }
  report.complete = report.missing.empty();

  m.num_scenes = report.scenes;
  m.num_views = report.views;
  m.scene_files.clear();
  for (const auto& f : files) m.scene_files.push_back(f.second);
  // Rebuilt keys first, in a fixed order; keys of the previous dataset.json (split, ...) after.
  ojson out = ojson::object();
  for (const char* key : {"objects_manifest_sha256", "gripper_file", "gripper_file_sha256"}) {
    if (extra.contains(key)) out[key] = extra[key];
  }
  out["planned_scenes"] = RangesJson(planned);
  out["complete"] = report.complete;
  out["missing_scenes"] = report.missing;
  out["failed_scenes"] = failed;
  out["unsettled_scenes"] = unsettled;
  out["counts"] = {{"settled_scenes", settled},
                   {"objects", objects},
                   {"spawned_objects", spawned},
                   {"removed_objects", removed},
                   {"max_penetration_m", max_penetration_m},
                   {"max_float_m", max_float_m}};
  if (options.class_fractions) out["class_fractions"] = classes.Json();
  for (auto it = extra.begin(); it != extra.end(); ++it) {
    if (!out.contains(it.key()) && it.key() != "class_fractions") out[it.key()] = it.value();
  }
  m.json_extra = out.dump();
  WriteDatasetManifest(dir, m);
  return report;
}

std::vector<int64_t> SplitDataset(const std::string& dir, const SplitOptions& o) {
  if (!(o.val >= 0 && o.test >= 0 && o.val + o.test <= 1.0)) {
    throw InputError("--val and --test must be fractions >= 0 with val + test <= 1");
  }
  DatasetLock lock(dir);
  lock.Lock(DatasetLock::kManifest, true);
  ScopedSlot hold(&lock, DatasetLock::kManifest);
  DatasetManifest m = ReadDatasetManifest(dir);
  if (m.scene_files.empty()) throw InputError(dir + "/dataset.json lists no scene files");
  std::vector<int64_t> indices;
  for (const auto& f : m.scene_files) {
    indices.push_back(IndexOfSceneFile(fs::path(f).filename().string(), ".h5"));
  }
  // 0 train, 1 val, 2 test.
  std::map<int64_t, int> split_of;
  ojson extra = ParseExtra(m);
  ojson split = {{"seed", o.seed},
                 {"val_fraction", o.val},
                 {"test_fraction", o.test},
                 {"mode", o.held_out_objects ? "held_out_objects" : "by_scene"}};
  if (!o.held_out_objects) {
    // A seeded Fisher-Yates shuffle of the scene indices; the first ones are test, then val.
    std::vector<int64_t> order = indices;
    RandomStream rng(o.seed, 0, "dataset-split");
    for (size_t k = order.size(); k > 1; --k) {
      std::swap(order[k - 1], order[rng.UniformInt(0, static_cast<int64_t>(k) - 1)]);
    }
    const auto n = static_cast<double>(order.size());
    const size_t n_test = static_cast<size_t>(std::llround(o.test * n));
    const size_t n_val = static_cast<size_t>(std::llround(o.val * n));
    for (size_t k = 0; k < order.size(); ++k) {
      split_of[order[k]] = k < n_test ? 2 : k < n_test + n_val ? 1 : 0;
    }
  } else {
    std::map<std::string, std::vector<std::string>> names_of;  // scene file -> object names
    std::set<std::string> all_names;
    for (const auto& f : m.scene_files) {
      SceneReadOptions meta;
      meta.images = false;
      const SceneRecord s = ReadScene((fs::path(dir) / f).string(), meta);
      for (const auto& obj : s.objects) {
        names_of[f].push_back(obj.name);
        all_names.insert(obj.name);
      }
    }
    std::vector<std::string> order(all_names.begin(), all_names.end());
    RandomStream rng(o.seed, 0, "dataset-split-objects");
    for (size_t k = order.size(); k > 1; --k) {
      std::swap(order[k - 1], order[rng.UniformInt(0, static_cast<int64_t>(k) - 1)]);
    }
    const auto n = static_cast<double>(order.size());
    const size_t n_test = static_cast<size_t>(std::llround(o.test * n));
    const size_t n_val = static_cast<size_t>(std::llround(o.val * n));
    std::map<std::string, int> object_split;
    ojson objects = {{"train", ojson::array()}, {"val", ojson::array()}, {"test", ojson::array()}};
    for (size_t k = 0; k < order.size(); ++k) {
      const int s = k < n_test ? 2 : k < n_test + n_val ? 1 : 0;
      object_split[order[k]] = s;
    }
    for (const auto& [name, s] : object_split) {
      objects[s == 0 ? "train" : s == 1 ? "val" : "test"].push_back(name);
    }
    split["objects"] = objects;
    for (size_t k = 0; k < m.scene_files.size(); ++k) {
      int s = 0;
      for (const auto& name : names_of[m.scene_files[k]]) s = std::max(s, object_split[name]);
      split_of[indices[k]] = s;
    }
  }
  std::vector<int64_t> counts(3, 0);
  ojson lists = {{"train", ojson::array()}, {"val", ojson::array()}, {"test", ojson::array()}};
  for (const auto& [index, s] : split_of) {
    ++counts[s];
    lists[s == 0 ? "train" : s == 1 ? "val" : "test"].push_back(index);
  }
  // "splits" is what readers use (name -> scene indices); "split_options" how it was made.
  extra["splits"] = lists;
  extra["split_options"] = split;
  m.json_extra = extra.dump();
  WriteDatasetManifest(dir, m);
  return counts;
}

}  // namespace bingrasp
