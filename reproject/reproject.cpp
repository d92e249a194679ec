#include "reproject/reproject.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <ostream>
#include <thread>

#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/options.h"
#include "formats/scene_io.h"
#include "reproject/capture.h"
#include "reproject/hand_label.h"

namespace bingrasp {

namespace fs = std::filesystem;

namespace {

// Raw class / bitmask PNGs (the palette PNGs are for people; these are for loaders).
template <typename T>
void WriteRawPng(const std::string& path, const Raster<T>& r) {
  cv::Mat m(r.height, r.width, sizeof(T) == 1 ? CV_8U : CV_16U, const_cast<T*>(r.data.data()));
  bool ok = false;
  try {
    ok = cv::imwrite(path, m, {cv::IMWRITE_PNG_COMPRESSION, 3});
  } catch (const cv::Exception& e) {
    throw WorkError(path + ": cannot write PNG: " + e.what());
  }
  if (!ok) throw WorkError(path + ": cannot write PNG");
}

}  // namespace

void WriteRawLabelPng(const std::string& path, const Raster<uint8_t>& label) {
  WriteRawPng(path, label);
}
void WriteRawLabelPng(const std::string& path, const Raster<uint16_t>& bits) {
  WriteRawPng(path, bits);
}

namespace {

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw WorkError(path + ": cannot write file");
}

double Share(int64_t part, int64_t whole) { return whole > 0 ? double(part) / double(whole) : 0.0; }

nlohmann::json StatsJson(const PropagationStats& s) {
  nlohmann::json j;
  j["pixels"] = s.pixels;
  j["labelled_share"] = Share(s.labelled, s.pixels);
  j["splatted_share"] = Share(s.splatted, s.pixels);
  j["ignored_share"] = {{"no_depth", Share(s.no_depth, s.pixels)},
                        {"no_labelled_depth", Share(s.no_labelled_depth, s.pixels)},
                        {"outside_view", Share(s.outside_view, s.pixels)},
                        {"occluded", Share(s.occluded, s.pixels)}};
  j["compared_share"] = Share(s.compared, s.pixels);
  j["depth_agreement_share"] = Share(s.agreed, s.compared);
  j["median_depth_residual_mm"] = s.median_abs_residual_m * 1000;
  return j;
}

}  // namespace

void ReprojectOptions::Declare(OptionTable* t) {
  t->Add("capture", &capture_dir, "capture folder (--capture wins)");
  t->Add("labelled_frame", &labelled_frame, "labelled frame name (\"\" = the LabelMe imagePath)");
  t->Add("depth_scale", &depth_scale,
         "stored depth units per metre (1000 = mm, 4000 = L515); 0 = the capture's");
  t->Rule(
      "depth_scale",
      [this] { return depth_scale == 0 || (depth_scale >= 1 && depth_scale <= 1e6); },
      "expected 0 (the capture's) or a scale in [1, 1e6] units per metre");
  t->Add("icp_enabled", &icp, "refine each relative pose with ICP (--icp)");
  t->Add("jobs", &jobs, "worker threads, 0 = all cores").Range(0, 4096).RunLevel();
  propagation.Declare(&t->Section("propagation", "label transfer and depth test"));
  icp_options.Declare(&t->Section("icp", "pose refinement"));
}

void ReprojectOptions::ReadConfig(const ConfigMap& config) {
  OptionTable table;
  Declare(&table);
  table.Read(config);
}

void ReprojectOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }

void ReprojectOptions::Check() const {
  if (capture_dir.empty()) throw InputError("--capture DIR is required");
  if (label_specs.empty())
    throw InputError("--label FILE is required (LabelMe JSON or label PNGs)");
  if (out_dir.empty() && write_images) throw InputError("--out DIR is required");
  CheckOptions(*this, "");
}

ReprojectReport RunReproject(const ReprojectOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  ReprojectReport report;
  CaptureDescription capture = DescribeCapture(options.capture_dir);
  if (options.depth_scale > 0) capture.depth_scale = options.depth_scale;
  const std::vector<CaptureFrame> frames = ListCaptureFrames(capture);
  report.capture_dir = options.capture_dir;
  report.capture_source = capture.source;

  // Which frame was labelled: given, or named by a LabelMe file's imagePath.
  int li = -1;
  if (!options.labelled_frame.empty()) {
    li = FindFrame(frames, options.labelled_frame);
  } else {
    for (const std::string& spec : options.label_specs) {
      if (fs::path(spec).extension() != ".json" || !fs::exists(spec)) continue;
      const std::string image = fs::path(LabelMeImagePath(spec)).filename().string();
      for (size_t i = 0; i < frames.size() && li < 0; ++i) {
        if (!image.empty() && fs::path(frames[i].color_path).filename().string() == image) {
          li = static_cast<int>(i);
        }
      }
    }
    if (li < 0) {
      throw InputError(
          "which frame is labelled? give --labelled-frame NAME (no LabelMe imagePath "
          "names a colour image of " +
          options.capture_dir + ")");
    }
  }
  report.labelled_frame = frames[li].name;
  const RgbdImages labelled_images = LoadFrameImages(frames[li], capture);
  const LabelMeOptions label_me = options.label_names_file.empty()
                                      ? LabelMeOptions{}
                                      : LabelMeOptions::FromFile(options.label_names_file);
  const LabelSet hand = LoadHandLabel(options.label_specs, labelled_images.intrinsics.width,
                                      labelled_images.intrinsics.height, label_me);
  {
    ConfigWriter w;
    options.Write(&w);
    report.config_yaml = w.Text();
  }

  // Stage every output in a sibling folder, renamed into place when all is written.
  std::string staging;
  if (options.write_images) {
    const fs::path out(options.out_dir);
    if (fs::exists(out) && !(fs::is_directory(out) && fs::is_empty(out)) && !options.overwrite) {
      throw InputError(options.out_dir +
                       ": output folder exists and is not empty (use --overwrite)");
    }
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (!fs::is_directory(parent)) {
      throw InputError(parent.string() + ": parent folder of --out does not exist");
    }
    staging = (parent / ("." + out.filename().string() + ".partial-" + std::to_string(getpid())))
                  .string();
    fs::remove_all(staging);
    fs::create_directory(staging);
  }
  const bool want_hdf5 = !options.hdf5_path.empty();

  std::vector<FrameReport> reports(frames.size());
  std::vector<ViewRecord> views(want_hdf5 ? frames.size() : 0);
  std::vector<std::exception_ptr> errors(frames.size());
  const Eigen::Matrix4d labelled_from_world = InverseRigid(frames[li].world_from_cam);
  const DepthView labelled_view{labelled_images.intrinsics, &labelled_images.depth_m};

  auto process = [&](size_t i) {
    const CaptureFrame& f = frames[i];
    FrameReport& fr = reports[i];
    fr.name = f.name;
    fr.is_labelled = static_cast<int>(i) == li;
    const RgbdImages images =
        static_cast<int>(i) == li ? labelled_images : LoadFrameImages(f, capture);
    const DepthView target_view{images.intrinsics, &images.depth_m};
    const Eigen::Matrix4d given = labelled_from_world * f.world_from_cam;
    Eigen::Matrix4d used = given;
    LabelSet labels;
    if (fr.is_labelled) {
      labels = hand;
      PropagationResult self =
          PropagateLabels(labelled_view, hand, target_view, given, options.propagation);
      fr.stats = fr.stats_given = self.stats;
    } else {
      if (options.icp) {
        fr.icp = RefinePose(labelled_view, target_view, given, options.icp_options);
        if (fr.icp.accepted) used = fr.icp.labelled_from_target;
      }
      PropagationResult res =
          PropagateLabels(labelled_view, hand, target_view, used, options.propagation);
      fr.stats = res.stats;
      fr.stats_given =
          fr.icp.accepted
              ? PropagateLabels(labelled_view, hand, target_view, given, options.propagation).stats
              : res.stats;
      labels = std::move(res.labels);
    }
    fr.world_from_cam = frames[li].world_from_cam * used;
    if (options.write_images) {
      const std::string base = (fs::path(staging) / f.name).string();
      const Raster<uint8_t>* overlay = nullptr;
      if (!labels.suction.empty()) {
        WriteRawPng(base + ".suction.png", labels.suction);
        WritePngLabel(base + ".suction.palette.png", labels.suction);
        overlay = &labels.suction;
      }
      if (!labels.finger.empty()) {
        WriteRawPng(base + ".finger.png", labels.finger);
        WritePngLabel(base + ".finger.palette.png", labels.finger);
        if (!overlay) overlay = &labels.finger;
      }
      if (!labels.finger_angles.empty())
        WriteRawPng(base + ".finger_angles.png", labels.finger_angles);
      if (overlay) WritePngOverlay(base + ".overlay.png", images.rgb, *overlay);
    }
    if (want_hdf5) {
      ViewRecord& v = views[i];
      v.intrinsics = images.intrinsics;
      v.world_from_cam = fr.world_from_cam;
      v.rgb = images.rgb;
      v.depth = images.depth_m;
      if (!labels.suction.empty()) v.labels_u8["suction"] = labels.suction;
      if (!labels.finger.empty()) v.labels_u8["finger"] = labels.finger;
      if (!labels.finger_angles.empty()) v.labels_u16["finger_angles"] = labels.finger_angles;
    }
  };

  try {
    ProgressLine progress("reproject", static_cast<long long>(frames.size()));
    std::atomic<size_t> next{0}, done{0};
    const int jobs =
        std::max(1, std::min<int>(ResolveJobs(options.jobs), static_cast<int>(frames.size())));
    auto worker = [&]() {
      for (size_t i = next++; i < frames.size(); i = next++) {
        try {
          process(i);
        } catch (...) {
          errors[i] = std::current_exception();
        }
        progress.Update(static_cast<long long>(++done));
      }
    };
    std::vector<std::thread> pool;
    for (int j = 1; j < jobs; ++j) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    progress.Finish();
    // The first failing frame in capture order decides the message (same whatever --jobs).
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
    report.frames = std::move(reports);
    for (const FrameReport& fr : report.frames) {
      if (fr.icp.attempted && !fr.icp.accepted) {
        report.warnings.push_back("frame " + fr.name + ": ICP rejected: " + fr.icp.message);
      }
    }
    report.seconds_total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string json = ReportJson(report);
    if (options.write_images) {
      WriteTextFile((fs::path(staging) / "config.yaml").string(), report.config_yaml);
      if (options.report_path.empty())
        WriteTextFile((fs::path(staging) / "report.json").string(), json);
    }
    if (want_hdf5) {
      SceneRecord scene;
      scene.generator_version = std::string("bingrasp-reproject ") + BingraspVersion();
      scene.git_sha = BingraspGitSha();
      scene.config_yaml = report.config_yaml;
      scene.manifest_path = options.capture_dir;
      scene.views = std::move(views);
      WriteScene(options.hdf5_path, scene);
    }
    if (!options.report_path.empty()) {
      const std::string tmp = options.report_path + ".partial";
      WriteTextFile(tmp, json);
      fs::rename(tmp, options.report_path);
    }
    if (options.write_images) {
      const fs::path out(options.out_dir);
      if (fs::exists(out)) {
        const std::string old = staging + ".old";
        fs::rename(out, old);
        fs::rename(staging, out);
        fs::remove_all(old);
      } else {
        fs::rename(staging, out);
      }
    }
  } catch (...) {
    if (!staging.empty()) {
      std::error_code ec;
      fs::remove_all(staging, ec);
    }
    throw;
  }
  return report;
}

std::string ReportJson(const ReprojectReport& r) {
  nlohmann::json j;
  j["tool"] = "bingrasp-reproject";
  j["version"] = BingraspVersion();
  j["git_sha"] = BingraspGitSha();
  j["capture"] = r.capture_dir;
  j["capture_description"] = r.capture_source;
  j["labelled_frame"] = r.labelled_frame;
  j["config"] = r.config_yaml;
  j["seconds_total"] = r.seconds_total;
  j["warnings"] = r.warnings;
  nlohmann::json frames = nlohmann::json::array();
  double sum_labelled = 0, sum_agree = 0;
  int targets = 0;
  for (const FrameReport& f : r.frames) {
    nlohmann::json fj = StatsJson(f.stats);
    fj["frame"] = f.name;
    fj["role"] = f.is_labelled ? "labelled" : "target";
    std::vector<double> pose(16);
    for (int k = 0; k < 16; ++k) pose[k] = f.world_from_cam(k / 4, k % 4);
    fj["world_from_cam"] = pose;
    nlohmann::json icp;
    icp["attempted"] = f.icp.attempted;
    if (f.icp.attempted) {
      icp["accepted"] = f.icp.accepted;
      icp["correction_mm"] = f.icp.correction_m * 1000;
      icp["correction_deg"] = f.icp.correction_deg;
      icp["rms_mm"] = f.icp.rms_m * 1000;
      icp["points"] = f.icp.points;
      icp["message"] = f.icp.message;
      icp["depth_agreement_share_given_pose"] = Share(f.stats_given.agreed, f.stats_given.compared);
      icp["median_depth_residual_mm_given_pose"] = f.stats_given.median_abs_residual_m * 1000;
    }
    fj["icp"] = icp;
    frames.push_back(fj);
    if (!f.is_labelled) {
      ++targets;
      sum_labelled += Share(f.stats.labelled, f.stats.pixels);
      sum_agree += Share(f.stats.agreed, f.stats.compared);
    }
  }
  j["frames"] = frames;
  j["summary"] = {{"target_frames", targets},
                  {"mean_labelled_share", targets ? sum_labelled / targets : 0.0},
                  {"mean_depth_agreement_share", targets ? sum_agree / targets : 0.0}};
  return j.dump(2) + "\n";
}

void PrintReportTable(const ReprojectReport& r, std::ostream& out) {
  char line[320];
  out << "labelled frame: " << r.labelled_frame << "   capture: " << r.capture_dir << " ("
      << r.capture_source << ")\n";
  std::snprintf(line, sizeof line, "%-16s %9s %9s %9s %9s %9s %9s %10s %9s %9s\n", "frame",
                "labelled", "no_depth", "outside", "occluded", "splatted", "agree", "resid_mm",
                "icp_mm", "icp_deg");
  out << line;
  auto pct = [](int64_t a, int64_t b) { return 100.0 * Share(a, b); };
  for (const FrameReport& f : r.frames) {
    const PropagationStats& s = f.stats;
    char icp_mm[32] = "-", icp_deg[32] = "-";
    if (f.icp.attempted && f.icp.converged) {
      std::snprintf(icp_mm, sizeof icp_mm, "%.1f%s", f.icp.correction_m * 1000,
                    f.icp.accepted ? "" : "!");
      std::snprintf(icp_deg, sizeof icp_deg, "%.2f%s", f.icp.correction_deg,
                    f.icp.accepted ? "" : "!");
    }
    std::snprintf(line, sizeof line,
                  "%-16s %8.1f%% %8.1f%% %8.1f%% %8.1f%% %8.1f%% %8.1f%% %10.2f %9s %9s%s\n",
                  f.name.c_str(), pct(s.labelled, s.pixels),
                  pct(s.no_depth + s.no_labelled_depth, s.pixels), pct(s.outside_view, s.pixels),
                  pct(s.occluded, s.pixels), pct(s.splatted, s.pixels), pct(s.agreed, s.compared),
                  s.median_abs_residual_m * 1000, icp_mm, icp_deg,
                  f.is_labelled ? "  (hand label)" : "");
    out << line;
  }
  out << "shares of all pixels; agree = depth within tau among pixels both frames see; "
         "! = ICP correction rejected\n";
  std::snprintf(line, sizeof line, "total %.2f s\n", r.seconds_total);
  out << line;
}

}  // namespace bingrasp
