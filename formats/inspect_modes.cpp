#include "formats/inspect_modes.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "formats/cli.h"
#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/preview.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

std::string SceneName(int64_t index) {
  char b[32];
  std::snprintf(b, sizeof(b), "scene_%06lld", static_cast<long long>(index));
  return b;
}

SceneRecord LoadWithLabels(const std::string& scene_path, const std::string& sidecar) {
  SceneRecord s = ReadScene(scene_path);
  if (!sidecar.empty()) ReadSidecarLabels(sidecar, &s);
  return s;
}

std::string SidecarIn(const std::string& labels_dir, int64_t index) {
  const std::string p = (fs::path(labels_dir) / SidecarFileName(index)).string();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    throw InputError(p + ": the label set has no sidecar for scene " + std::to_string(index));
  }
  return p;
}

bool IsImage(const std::string& p) {
  const std::string e = fs::path(p).extension().string();
  return e == ".png" || e == ".pgm" || e == ".PNG";
}

bool IsSidecarSet(const std::string& p) {
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p.size() > 10 && p.substr(p.size() - 10) == ".labels.h5";
  if (!fs::is_directory(p, ec)) return false;
  for (const auto& e : fs::directory_iterator(p, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 10 && n.substr(n.size() - 10) == ".labels.h5") return true;
  }
  return false;
}

nlohmann::ordered_json DiffJson(const ViewDiff& d) {
  nlohmann::ordered_json j = {{"scene", d.scene_index}, {"view", d.view}, {"equal", d.equal}};
  nlohmann::ordered_json maps = nlohmann::ordered_json::array();
  for (const MapDiff& m : d.maps) {
    nlohmann::ordered_json mj = {{"name", m.name}};
    if (!m.problem.empty()) mj["problem"] = m.problem;
    if (m.name.rfind("scores/", 0) == 0) {
      mj["max_abs_diff"] = std::isfinite(m.max_abs_diff) ? m.max_abs_diff : -1.0;
      mj["at"] = {m.max_u, m.max_v};
      mj["over_tolerance_px"] = m.over_tolerance_px;
    } else {
      mj["changed_px"] = m.changed_px;
      nlohmann::ordered_json t = nlohmann::ordered_json::object();
      for (const auto& [k, n] : m.transitions) {
        t[LabelClassName(m.name, k.first) + "->" + LabelClassName(m.name, k.second)] = n;
      }
      if (!m.transitions.empty()) mj["transitions"] = t;
      if (!m.bin_changed.empty()) {
        mj["bins_changed_px"] =
            std::vector<int64_t>(m.bin_changed.begin(), m.bin_changed.begin() + 12);
      }
    }
    maps.push_back(mj);
  }
  j["maps"] = maps;
  return j;
}

}  // namespace

int RunPreview(const std::string& path, const std::string& labels_dir, const std::string& out) {
  const std::vector<std::string> scenes = ResolveScenePaths(path);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw WorkError(out + ": cannot create the folder (" + ec.message() + ")");
  std::vector<std::string> names, sheets;
  std::vector<std::map<std::string, double>> fractions;
  for (const std::string& file : scenes) {
    const int64_t index = SceneIndexOfFile(file);
    const SceneRecord s =
        LoadWithLabels(file, labels_dir.empty() ? "" : SidecarIn(labels_dir, index));
    const std::string name = SceneName(index);
    fs::create_directories(fs::path(out) / name);
    std::vector<Raster<uint8_t>> rows;
    std::vector<std::string> captions;
    for (size_t v = 0; v < s.views.size(); ++v) {
      const std::vector<PreviewPanel> panels = ViewPanels(s.views[v]);
      char stem[32];
      std::snprintf(stem, sizeof(stem), "view_%03zu_", v);
      for (const auto& p : panels) {
        WritePngRgb((fs::path(out) / name / (stem + p.name + ".png")).string(), p.rgb);
      }
      rows.push_back(PanelRow(panels, 320));
      captions.push_back(name + " view " + std::to_string(v));
    }
    const std::string sheet = name + "_sheet.png";
    WritePngRgb((fs::path(out) / sheet).string(), StackRows(rows, captions));
    names.push_back(name);
    sheets.push_back(sheet);
    fractions.push_back(ClassFractions(s));
    std::cerr << "bingrasp-inspect: " << name << ": " << s.views.size() << " views -> "
              << (fs::path(out) / sheet).string() << "\n";
  }
  WritePreviewIndex(
      out, "bingrasp preview of " + path + (labels_dir.empty() ? "" : " with labels " + labels_dir),
      names, fractions, sheets);
  std::cout << "preview: " << scenes.size() << " scene(s) -> "
            << (fs::path(out) / "index.html").string() << "\n";
  return kExitOk;
}

int RunDiff(const DiffRequest& r) {
  std::vector<ViewDiff> diffs;
  std::vector<std::string> problems;
  auto write_pngs = [&](const ViewRecord& a, const ViewRecord& b, const ViewDiff& d) {
    if (r.png_dir.empty() || d.equal) return;
    std::error_code ec;
    fs::create_directories(r.png_dir, ec);
    if (ec) throw WorkError(r.png_dir + ": cannot create (" + ec.message() + ")");
    std::vector<PreviewPanel> panels;
    for (auto& [name, img] : DiffImages(a, b, d)) panels.push_back({name, std::move(img)});
    if (panels.empty()) return;
    char name[64];
    std::snprintf(name, sizeof(name), "diff_scene_%06lld_view_%03zu.png",
                  static_cast<long long>(d.scene_index), d.view);
    WritePngRgb((fs::path(r.png_dir) / name).string(), PanelRow(panels, panels[0].rgb.width));
  };
  if (IsImage(r.a) && IsImage(r.b)) {
    ViewRecord a, b;
    const std::string map = fs::path(r.a).stem().string();
    a.labels_u8[map] = ReadPngGray8(r.a);
    b.labels_u8[map] = ReadPngGray8(r.b);
    ViewDiff d = DiffViewLabels(a, b, r.tolerance);
    write_pngs(a, b, d);
    diffs.push_back(d);
  } else {
    std::map<int64_t, std::string> side_a, side_b;
    for (const auto& p : ResolveScenePaths(r.a)) side_a[SceneIndexOfFile(p)] = p;
    const bool sidecar = IsSidecarSet(r.b);
    if (sidecar) {
      std::error_code ec;
      const bool one_file = fs::is_regular_file(r.b, ec);
      if (one_file && side_a.size() != 1) {
        throw InputError(r.b + ": one sidecar file can only be compared with one scene file");
      }
      for (const auto& [idx, _] : side_a) {
        side_b[idx] = one_file ? r.b : SidecarIn(r.b, idx);
      }
    } else {
      for (const auto& p : ResolveScenePaths(r.b)) side_b[SceneIndexOfFile(p)] = p;
    }
    for (const auto& [idx, pa] : side_a) {
      const auto it = side_b.find(idx);
      if (it == side_b.end()) {
        problems.push_back(SceneName(idx) + " is only in " + r.a);
        continue;
      }
      const SceneRecord a = ReadScene(pa);
      const SceneRecord b = sidecar ? LoadWithLabels(pa, it->second) : ReadScene(it->second);
      if (a.views.size() != b.views.size()) {
        problems.push_back(SceneName(idx) + ": " + std::to_string(a.views.size()) +
                           " views in A, " + std::to_string(b.views.size()) + " in B");
        continue;
      }
      for (size_t v = 0; v < a.views.size(); ++v) {
        ViewDiff d = DiffViewLabels(a.views[v], b.views[v], r.tolerance);
        d.scene_index = idx;
        d.view = v;
        write_pngs(a.views[v], b.views[v], d);
        diffs.push_back(d);
      }
    }
    for (const auto& [idx, pb] : side_b) {
      if (!side_a.count(idx)) problems.push_back(SceneName(idx) + " is only in " + r.b);
    }
  }
  int64_t differing = 0;
  for (const auto& d : diffs) differing += !d.equal;
  const bool equal = differing == 0 && problems.empty();
  if (r.json) {
    nlohmann::ordered_json j = {{"a", r.a},
                                {"b", r.b},
                                {"equal", equal},
                                {"views_compared", diffs.size()},
                                {"views_differing", differing},
                                {"problems", problems}};
    nlohmann::ordered_json views = nlohmann::ordered_json::array();
    for (const auto& d : diffs) views.push_back(DiffJson(d));
    j["views"] = views;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "diff " << r.a << " -> " << r.b << "\n";
    for (const auto& p : problems) std::cout << "  " << p << "\n";
    for (const auto& d : diffs) std::cout << FormatViewDiff(d, r.verbose);
    std::cout << (equal ? "equal" : "DIFFERENT") << ": " << diffs.size() << " view(s) compared, "
              << differing << " differ" << (problems.empty() ? "" : ", scenes unpaired")
              << " (score tolerance " << r.tolerance.score << ", label tolerance "
              << r.tolerance.label_px << " px)";
    if (!r.png_dir.empty() && differing) std::cout << "; diff images in " << r.png_dir;
    std::cout << "\n";
  }
  return equal ? kExitOk : kExitWorkFailure;
}

namespace {

struct VerifyReport {
  bool json = false;
  int problems = 0;
  nlohmann::ordered_json findings = nlohmann::ordered_json::array();
  void Add(bool ok, const std::string& what, const std::string& path, const std::string& detail) {
    problems += !ok;
    if (json) {
      findings.push_back({{"ok", ok}, {"what", what}, {"path", path}, {"detail", detail}});
    } else if (!ok) {
      std::printf("PROBLEM %s %s: %s\n", what.c_str(), path.c_str(), detail.c_str());
    } else {
      std::printf("ok      %s %s%s%s\n", what.c_str(), path.c_str(), detail.empty() ? "" : ": ",
                  detail.c_str());
    }
  }
};

// A file recorded with its sha256: present and unchanged?
void VerifyFile(VerifyReport* report, const std::string& what, const std::string& path,
                const std::string& recorded_sha256) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    report->Add(false, what, path, "missing");
  } else if (recorded_sha256.empty()) {
    report->Add(true, what, path, "present (no sha256 recorded)");
  } else {
    const std::string now = Sha256OfFile(path);
    report->Add(now == recorded_sha256, what, path,
                now == recorded_sha256
                    ? "sha256 " + now.substr(0, 12) + " as recorded"
                    : "changed: sha256 now " + now + ", recorded " + recorded_sha256);
  }
}

}  // namespace

int RunVerify(const std::string& dir, bool json) {
  if (!fs::is_directory(dir)) throw InputError(dir + ": --verify takes a dataset folder");
  const DatasetManifest m = ReadDatasetManifest(dir);
  const nlohmann::json extra =
      m.json_extra.empty() ? nlohmann::json::object() : nlohmann::json::parse(m.json_extra);
  VerifyReport report;
  report.json = json;
  auto resolve = [&](const std::string& p) {
    return fs::path(p).is_absolute() ? p : (fs::path(dir) / p).lexically_normal().string();
  };

  // The object manifest, and the meshes it names now.
  std::map<std::string, std::string> mesh_of;  // object name -> mesh file now
  std::string manifest_path;
  if (m.objects_manifest.empty()) {
    report.Add(false, "manifest", dir + "/dataset.json", "records no objects_manifest");
  } else {
    manifest_path = resolve(m.objects_manifest);
    VerifyFile(&report, "manifest", manifest_path, extra.value("objects_manifest_sha256", ""));
    try {
      for (const ObjectSpec& o : LoadManifest(manifest_path).objects)
        mesh_of[o.name] = o.mesh_abspath;
    } catch (const InputError& e) {
      if (fs::exists(manifest_path)) report.Add(false, "manifest", manifest_path, e.what());
    }
  }
  if (extra.contains("gripper_file") && !extra["gripper_file"].get<std::string>().empty()) {
    VerifyFile(&report, "gripper", resolve(extra["gripper_file"].get<std::string>()),
               extra.value("gripper_file_sha256", ""));
  }

  // Every scene file listed: present, readable to the last image, made from this manifest;
  // its objects' meshes unchanged. Scene files on disk that dataset.json does not list too.
  std::map<std::string, std::pair<std::string, std::vector<int64_t>>> meshes;  // path -> sha
  std::set<std::string> listed;
  ProgressLine progress("verify", static_cast<long long>(m.scene_files.size()));
  long long done = 0, views = 0;
  for (const std::string& rel : m.scene_files) {
    const std::string path = (fs::path(dir) / rel).string();
    listed.insert(fs::path(path).lexically_normal().string());
    progress.Update(++done);
    SceneRecord scene;
    try {
      scene = ReadScene(path);
    } catch (const InputError& e) {
      report.Add(false, "scene", path, e.what());
      continue;
    }
    views += static_cast<long long>(scene.views.size());
    const std::string want = extra.value("objects_manifest_sha256", "");
    if (!want.empty() && !scene.manifest_sha256.empty() && scene.manifest_sha256 != want) {
      report.Add(false, "scene", path,
                 "made from another object manifest (sha256 " + scene.manifest_sha256 +
                     ", dataset.json records " + want + ")");
    }
    for (const SceneObject& o : scene.objects) {
      const auto it = mesh_of.find(o.name);
      if (it == mesh_of.end()) {
        if (!mesh_of.empty())
          report.Add(false, "object", path, "'" + o.name + "' is not in the manifest any more");
        continue;
      }
      auto& entry = meshes[it->second];
      if (entry.first.empty()) entry.first = o.mesh_sha256;
      if (entry.first != o.mesh_sha256) {
        report.Add(false, "mesh", it->second,
                   "scenes recorded two different sha256 for '" + o.name + "'");
      }
      entry.second.push_back(scene.scene_index);
    }
  }
  progress.Finish();
  for (const auto& [path, entry] : meshes) VerifyFile(&report, "mesh", path, entry.first);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "scenes", ec)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".h5" || name.find(".tmp-") != std::string::npos) continue;
    if (!listed.count(e.path().lexically_normal().string())) {
      report.Add(false, "scene", e.path().string(),
                 "on disk but not in dataset.json (run bingrasp-dataset merge)");
    }
  }
  if (json) {
    nlohmann::ordered_json out;
    out["dataset"] = dir;
    out["scenes"] = m.scene_files.size();
    out["views"] = views;
    out["meshes"] = meshes.size();
    out["problems"] = report.problems;
    out["findings"] = report.findings;
    std::printf("%s\n", out.dump(2).c_str());
  } else if (report.problems == 0) {
    std::printf(
        "verify: %s is whole: %zu scenes (%lld views) decode, %zu meshes, the manifest "
        "and gripper are the ones that made it\n",
        dir.c_str(), m.scene_files.size(), views, meshes.size());
  } else {
    std::printf("verify: %s: %d problem(s)\n", dir.c_str(), report.problems);
  }
  return report.problems == 0 ? kExitOk : kExitWorkFailure;
}

}  // namespace bingrasp
