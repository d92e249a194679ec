#include "reproject/reproject.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <ostream>
#include <thread>

#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "formats/options.h"
#include "formats/parallel.h"
#include "formats/scene_io.h"
#include "formats/scene_validate.h"
#include "reproject/capture.h"
#include "reproject/hand_label.h"
#include "reproject/pose_graph.h"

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

double Share(int64_t part, int64_t whole) { return whole > 0 ? double(part) / double(whole) : 0.0; }

ClassCounts CountClasses(const Raster<uint8_t>& r) {
  ClassCounts c{0, 0, 0, 0};
  for (uint8_t x : r.data) ++c[x < 3 ? x : 3];
  return c;
}

nlohmann::json StatsJson(const FrameReport& f) {
  const PropagationStats& s = f.stats;
  nlohmann::json j;
  j["pixels"] = s.pixels;
  j["coverage_share"] = Share(s.covered, s.labelled_surface);
  j["depth_agreement_share"] = Share(s.agreed, s.compared);
  j["normal_test_pass_share"] = Share(s.labelled, s.agreed);
  j["labelled_share"] = Share(f.labelled_pixels, s.pixels);
  j["splatted_share"] = Share(s.splatted, s.pixels);
  j["compared_share"] = Share(s.compared, s.pixels);
  j["ignored_share"] = {{"no_depth", Share(s.no_depth, s.pixels)},
                        {"no_labelled_depth", Share(s.no_labelled_depth, s.pixels)},
                        {"outside_view", Share(s.outside_view, s.pixels)},
                        {"occluded", Share(s.occluded, s.pixels)}};
  j["median_depth_residual_m"] = s.median_abs_residual_m;
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [map, c] : f.class_pixels) {
    // c[k] counts the map's k-th class (formats/labels.h, value order; the last is 255).
    const std::vector<LabelClass> names = MapClasses(map);
    for (int k = 0; k < 4; ++k) classes[map][names[k].name] = c[k];
  }
  j["label_pixels"] = classes;
  return j;
}

// Which labelled frame each label file belongs to.
struct LabelGroup {
  int frame = -1;
  std::vector<std::string> specs;
};

std::vector<LabelGroup> GroupLabels(const ReprojectOptions& o,
                                    const std::vector<CaptureFrame>& frames) {
  std::vector<LabelGroup> groups;
  auto add = [&](int frame, const std::string& spec) {
    for (LabelGroup& g : groups) {
      if (g.frame == frame) {
        g.specs.push_back(spec);
        return;
      }
    }
    groups.push_back({frame, {spec}});
  };
  const int given = o.labelled_frame.empty() ? -1 : FindFrame(frames, o.labelled_frame);
  for (const std::string& spec : o.label_specs) {
    const size_t eq = spec.find('=');
    const bool has_kind = eq != std::string::npos && !fs::exists(spec);
    const std::string path = has_kind ? spec.substr(eq + 1) : spec;
    if (!fs::exists(path)) throw InputError(path + ": label file not found (--label)");
    if (!has_kind && fs::path(path).extension() == ".json") {
      const std::string image = LabelMeImagePath(path);
      const std::string base = fs::path(image).filename().string();
      int match = -1;
      for (size_t i = 0; i < frames.size() && match < 0 && !base.empty(); ++i) {
        if (fs::path(frames[i].color_path).filename().string() == base) match = static_cast<int>(i);
      }
      if (match < 0 && given < 0) {
        throw InputError(path + ": " +
                         (image.empty() ? std::string("has no imagePath")
                                        : "imagePath '" + image + "' matches no colour image") +
                         " of the capture " + o.capture_dir + "; give --labelled-frame NAME");
      }
      add(match >= 0 ? match : given, spec);
    } else {
      if (given < 0) {
        throw InputError(path + ": a label PNG needs --labelled-frame NAME (which frame is it?)");
      }
      add(given, spec);
    }
  }
  std::sort(groups.begin(), groups.end(),
            [](const LabelGroup& a, const LabelGroup& b) { return a.frame < b.frame; });
  return groups;
}

// Votes of several labelled frames on one map: majority; ties -> `none`; for class maps
// success against failure -> ignore whatever the counts.
void FuseMap(const std::vector<const Raster<uint8_t>*>& votes, bool class_map, uint8_t none,
             Raster<uint8_t>* out) {
  for (size_t p = 0; p < out->data.size(); ++p) {
    int count[3] = {0, 0, 0};
    for (const Raster<uint8_t>* v : votes) {
      if (!v->empty() && v->data[p] < 3) ++count[v->data[p]];
    }
    uint8_t value = none;
    if (class_map && count[kLabelSuccess] > 0 && count[kLabelFailure] > 0) {
      value = kLabelIgnore;
    } else {
      int best = -1, best_count = 0;
      bool tie = false;
      for (int k = 0; k < 3; ++k) {
        if (count[k] > best_count) {
          best = k, best_count = count[k], tie = false;
        } else if (count[k] == best_count && count[k] > 0) {
          tie = true;
        }
      }
      if (best >= 0 && !tie) value = static_cast<uint8_t>(best);
    }
    out->data[p] = value;
  }
}

struct FrameData {
  RgbdImages images;
  std::unique_ptr<IcpCloud> cloud;
  DepthView view() const { return {images.intrinsics, &images.depth_m}; }
};

// Depth agreement (no normal test) of `target` against `labelled` under a pose.
double DepthAgreementShare(const FrameData& labelled, const FrameData& target,
                           const Eigen::Matrix4d& labelled_from_target,
                           const PropagationOptions& options) {
  return CountDepthAgreement(labelled.view(), target.view(), labelled_from_target, options).share();
}

std::string Describe(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// Keeps a refined pose only when it raises the frame's depth agreement with its reference.
void DecideRefinement(const FrameData& ref, const FrameData& target,
                      const Eigen::Matrix4d& world_from_ref,
                      const Eigen::Matrix4d& world_from_given,
                      const Eigen::Matrix4d& world_from_refined, const PropagationOptions& p,
                      RefinementReport* r, Eigen::Matrix4d* world_from_used) {
  const Eigen::Matrix4d ref_from_world = InverseRigid(world_from_ref);
  r->agreement_before = DepthAgreementShare(ref, target, ref_from_world * world_from_given, p);
  r->agreement_after = DepthAgreementShare(ref, target, ref_from_world * world_from_refined, p);
  const Eigen::Matrix4d correction = InverseRigid(world_from_given) * world_from_refined;
  r->correction_m = correction.topRightCorner<3, 1>().norm();
  r->correction_deg = RotationDeg(correction);
  if (r->agreement_after > r->agreement_before) {
    r->accepted = true;
    r->reason = Describe("accepted: agreement %.2f%% -> %.2f%%", 100 * r->agreement_before,
                         100 * r->agreement_after);
    *world_from_used = world_from_refined;
  } else {
    r->accepted = false;
    r->reason = Describe("rejected: agreement %.2f%% -> %.2f%% does not improve; given pose kept",
                         100 * r->agreement_before, 100 * r->agreement_after);
    *world_from_used = world_from_given;
  }
}

Eigen::Matrix<double, 6, 6> IcpInformation(const IcpResult& r) {
  const double sigma = std::max(r.rms_m, 5e-4);
  return r.information / (sigma * sigma);
}

// Pose graph over the capture: ICP between neighbours (i, i+1) and from every frame to every
// labelled frame (initialised from the neighbour-chain solution), with the given relative
// poses of neighbours as a weak prior (sigma = the ICP bounds). Anchor: the first labelled
// frame. Returns refined world_from_cam per frame; fills each frame's registration to its
// reference in `icp_to_ref`.
std::vector<Eigen::Matrix4d> RefineGlobal(
    const std::vector<CaptureFrame>& frames, const std::vector<FrameData>& data,
    const std::vector<int>& labelled, const std::vector<int>& reference, const ReprojectOptions& o,
    int jobs, std::vector<IcpResult>* icp_to_ref, std::vector<std::string>* warnings) {
  const int n = static_cast<int>(frames.size());
  std::vector<Eigen::Matrix4d> given(n);
  for (int i = 0; i < n; ++i) given[i] = frames[i].world_from_cam;
  const double sr = o.icp_options.max_correction_deg * 3.14159265358979323846 / 180;
  const double st = o.icp_options.max_correction_m;
  Eigen::Matrix<double, 6, 6> prior = Eigen::Matrix<double, 6, 6>::Zero();
  prior.diagonal() << 1 / (sr * sr), 1 / (sr * sr), 1 / (sr * sr), 1 / (st * st), 1 / (st * st),
      1 / (st * st);
  std::vector<PoseEdge> edges;
  for (int i = 0; i + 1 < n; ++i) {
    edges.push_back({i, i + 1, InverseRigid(given[i]) * given[i + 1], prior});
  }
  std::mutex mu;
  auto add_icp_edges = [&](const std::vector<std::pair<int, int>>& pairs,
                           const std::vector<Eigen::Matrix4d>& start) {
    std::vector<IcpResult> results(pairs.size());
    ParallelFor(static_cast<int>(pairs.size()), jobs, [&](size_t k) {
      const auto [i, j] = pairs[k];
      results[k] = RefinePose(*data[i].cloud, *data[j].cloud, InverseRigid(start[i]) * start[j],
                              o.icp_options);
    });
    for (size_t k = 0; k < pairs.size(); ++k) {
      const auto [i, j] = pairs[k];
      const IcpResult& r = results[k];
      if (reference[j] == i && !data.empty()) (*icp_to_ref)[j] = r;
      if (!r.accepted) {
        std::lock_guard<std::mutex> lock(mu);
        warnings->push_back("global: edge " + frames[i].name + " - " + frames[j].name +
                            " dropped: " + (r.message.empty() ? "ICP failed" : r.message));
        continue;
      }
      edges.push_back({i, j, r.refined, IcpInformation(r)});
    }
  };
  std::vector<std::pair<int, int>> neighbours;
  for (int i = 0; i + 1 < n; ++i) neighbours.emplace_back(i, i + 1);
  add_icp_edges(neighbours, given);
  const int anchor = labelled.front();
  std::vector<Eigen::Matrix4d> chain = SolvePoseGraph(given, edges, anchor).world_from_node;
  std::vector<std::pair<int, int>> to_labelled;
  for (int l : labelled) {
    for (int j = 0; j < n; ++j) {
      if (j != l && std::abs(j - l) > 1) to_labelled.emplace_back(l, j);
    }
  }
  // Neighbour edges to a labelled frame double as its reference registration.
  for (int j = 0; j < n; ++j) {
    const int r = reference[j];
    if (r >= 0 && r != j && std::abs(j - r) <= 1) {
      (*icp_to_ref)[j] = RefinePose(*data[r].cloud, *data[j].cloud,
                                    InverseRigid(chain[r]) * chain[j], o.icp_options);
    }
  }
  add_icp_edges(to_labelled, chain);
  return SolvePoseGraph(chain, edges, anchor).world_from_node;
}

}  // namespace

void WriteRawLabelPng(const std::string& path, const Raster<uint8_t>& label) {
  WriteRawPng(path, label);
}
void WriteRawLabelPng(const std::string& path, const Raster<uint16_t>& bits) {
  WriteRawPng(path, bits);
}

double ViewDistance(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  const Eigen::Matrix4d ab = InverseRigid(a) * b;
  return ab.topRightCorner<3, 1>().norm() + 0.5 * RotationDeg(ab) * 3.14159265358979323846 / 180;
}

void CheckWritableFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw InputError(path + ": " + what + " is a folder, expected a file path");
  }
  const fs::path p(path);
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError(path + ": " + what + ": folder " + parent.string() + " does not exist");
  }
  const std::string probe =
      (parent / ("." + p.filename().string() + ".probe-" + std::to_string(getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    throw InputError(path + ": " + what + " cannot be written (folder " + parent.string() + ": " +
                     std::strerror(errno) + ")");
  }
  ::close(fd);
  ::unlink(probe.c_str());
  if (fs::exists(path, ec) && ::access(path.c_str(), W_OK) != 0) {
    throw InputError(path + ": " + what + " exists and is not writable");
  }
}

static const char* RefineName(RefineMode m) {
  return m == RefineMode::kNone ? "none" : m == RefineMode::kPairwise ? "pairwise" : "global";
}

void ReprojectOptions::Declare(OptionTable* t) {
  t->Add("capture", &capture_dir, "capture folder (--capture wins)");
  t->Add("labelled_frame", &labelled_frame, "labelled frame name (\"\" = the LabelMe imagePath)");
  t->Add("depth_scale", &depth_scale,
         "stored depth units per metre (1000 = mm, 4000 = L515); 0 = the capture's");
  t->Rule(
      "depth_scale",
      [this] { return depth_scale == 0 || (depth_scale >= 1 && depth_scale <= 1e6); },
      "expected 0 (the capture's) or a scale in [1, 1e6] units per metre");
  t->AddEnum("refine", &refine,
             {{"none", RefineMode::kNone},
              {"pairwise", RefineMode::kPairwise},
              {"global", RefineMode::kGlobal}},
             "pose refinement: none, pairwise ICP to the labelled frame, or a global pose graph");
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

namespace {

// Checks every output path before any work, and sets up the staging folder.
std::string PrepareOutputs(const ReprojectOptions& o, std::vector<std::string>* warnings) {
  if (!o.report_path.empty()) CheckWritableFile(o.report_path, "--report");
  if (!o.hdf5_path.empty()) CheckWritableFile(o.hdf5_path, "--hdf5");
  if (!o.write_images) return "";
  const fs::path out(o.out_dir);
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw InputError(o.out_dir + ": --out exists and is a file, expected a folder");
  }
  if (fs::exists(out, ec) && !fs::is_empty(out, ec) && !o.overwrite) {
    throw InputError(o.out_dir + ": output folder exists and is not empty (use --overwrite)");
  }
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError(parent.string() + ": parent folder of --out does not exist");
  }
  std::vector<std::string> removed;
  const std::string staging = CreateStagingFolder(o.out_dir, &removed);
  for (const std::string& r : removed) {
    warnings->push_back("removed " + r + " left by a run that was killed");
  }
  return staging;
}

int64_t PixelsWithDepth(const Raster<float>& depth_m) {
  return std::count_if(depth_m.data.begin(), depth_m.data.end(),
                       [](float z) { return z > 0.0f && std::isfinite(z); });
}

// Labels of frame `target` from every labelled frame, nearest view first: a pixel takes the
// label of the nearest labelled frame that reaches it.
struct Propagated {
  LabelSet labels;
  PropagationStats stats;  // against the nearest labelled frame
  int64_t labelled_pixels = 0;
};

Propagated PropagateFromAll(const std::vector<FrameData>& data, const std::vector<int>& order,
                            const std::vector<LabelSet>& hand_of_frame,
                            const std::vector<Eigen::Matrix4d>& world_from, int target,
                            const PropagationOptions& p) {
  Propagated out;
  Raster<uint8_t> taken;
  for (size_t k = 0; k < order.size(); ++k) {
    const int l = order[k];
    const Eigen::Matrix4d l_from_t = InverseRigid(world_from[l]) * world_from[target];
    PropagationResult res =
        PropagateLabels(data[l].view(), hand_of_frame[l], data[target].view(), l_from_t, p);
    if (k == 0) {
      out.stats = res.stats;
      taken = Raster<uint8_t>(res.fate.width, res.fate.height, 1, 0);
      out.labels = std::move(res.labels);
      for (size_t i = 0; i < res.fate.data.size(); ++i) {
        const auto f = static_cast<PixelFate>(res.fate.data[i]);
        taken.data[i] = f == PixelFate::kLabelled || f == PixelFate::kSplatted;
      }
      continue;
    }
    auto fill8 = [&](Raster<uint8_t>* dst, const Raster<uint8_t>& src, uint8_t none, size_t i) {
      if (src.empty()) return;
      if (dst->empty()) *dst = Raster<uint8_t>(src.width, src.height, 1, none);
      dst->data[i] = src.data[i];
    };
    for (size_t i = 0; i < res.fate.data.size(); ++i) {
      const auto f = static_cast<PixelFate>(res.fate.data[i]);
      if (taken.data[i] || !(f == PixelFate::kLabelled || f == PixelFate::kSplatted)) continue;
      taken.data[i] = 1;
      fill8(&out.labels.suction, res.labels.suction, kLabelIgnore, i);
      fill8(&out.labels.finger, res.labels.finger, kLabelIgnore, i);
      fill8(&out.labels.material, res.labels.material, kMaterialNone, i);
      if (!res.labels.finger_angles.empty()) {
        if (out.labels.finger_angles.empty())
          out.labels.finger_angles = Raster<uint16_t>(res.fate.width, res.fate.height, 1, 0);
        out.labels.finger_angles.data[i] = res.labels.finger_angles.data[i];
      }
    }
  }
  for (uint8_t t : taken.data) out.labelled_pixels += t;
  return out;
}

// Fuses the hand labels of several labelled frames in 3D: each labelled frame's maps become
// the vote of every labelled frame that sees the same surface (its own included).
std::vector<LabelSet> FuseHandLabels(const std::vector<FrameData>& data,
                                     const std::vector<int>& labelled,
                                     const std::vector<LabelSet>& hand_of_frame,
                                     const std::vector<Eigen::Matrix4d>& world_from,
                                     const PropagationOptions& p) {
  std::vector<LabelSet> fused = hand_of_frame;
  if (labelled.size() < 2) return fused;
  for (int a : labelled) {
    std::vector<LabelSet> seen;
    for (int b : labelled) {
      if (b == a) continue;
      PropagationOptions q = p;
      q.splat_missing_depth = false;
      seen.push_back(PropagateLabels(data[b].view(), hand_of_frame[b], data[a].view(),
                                     InverseRigid(world_from[b]) * world_from[a], q)
                         .labels);
    }
    auto fuse = [&](Raster<uint8_t> LabelSet::*map, bool class_map, uint8_t none) {
      std::vector<const Raster<uint8_t>*> votes{&(hand_of_frame[a].*map)};
      for (const LabelSet& s : seen) votes.push_back(&(s.*map));
      bool any = false;
      int w = 0, h = 0;
      for (const Raster<uint8_t>* v : votes) {
        if (!v->empty()) any = true, w = v->width, h = v->height;
      }
      if (!any) return;
      Raster<uint8_t> out(w, h, 1, none);
      FuseMap(votes, class_map, none, &out);
      fused[a].*map = std::move(out);
    };
    fuse(&LabelSet::suction, true, kLabelIgnore);
    fuse(&LabelSet::finger, true, kLabelIgnore);
    fuse(&LabelSet::material, false, kMaterialNone);
    // Angle bits stay the frame's own where the fused finger map still says success.
    if (!fused[a].finger_angles.empty() && !fused[a].finger.empty()) {
      for (size_t i = 0; i < fused[a].finger_angles.data.size(); ++i) {
        if (fused[a].finger.data[i] != kLabelSuccess) fused[a].finger_angles.data[i] = 0;
      }
    }
  }
  return fused;
}

void WriteFrameOutputs(const std::string& base, const LabelSet& labels,
                       const Raster<uint8_t>& rgb) {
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
  if (!labels.finger_angles.empty()) WriteRawPng(base + ".finger_angles.png", labels.finger_angles);
  if (!labels.material.empty()) WriteRawPng(base + ".material.png", labels.material);
  if (overlay) WritePngOverlay(base + ".overlay.png", rgb, *overlay);
}

// The resolved config: the options as given plus what was used (labelled frames, depth scale).
std::string ResolvedConfigYaml(const ReprojectOptions& options,
                               const std::vector<std::string>& labelled_frames,
                               double depth_scale) {
  ReprojectOptions used = options;
  std::string names;
  for (const std::string& s : labelled_frames) names += (names.empty() ? "" : ",") + s;
  used.labelled_frame = names;
  used.depth_scale = depth_scale;
  ConfigWriter w;
  used.Write(&w);
  return w.Text();
}

// Each frame's labelled frames, nearest first by the given poses (a labelled frame first of
// all itself); its reference is the first of them.
void OrderByDistance(const std::vector<Eigen::Matrix4d>& given, const std::vector<int>& labelled,
                     std::vector<int>* reference, std::vector<std::vector<int>>* order) {
  const int n = static_cast<int>(given.size());
  reference->assign(n, 0);
  order->assign(n, {});
  for (int i = 0; i < n; ++i) {
    std::vector<int>& o = (*order)[i];
    o = labelled;
    std::stable_sort(o.begin(), o.end(), [&](int a, int b) {
      return ViewDistance(given[a], given[i]) < ViewDistance(given[b], given[i]);
    });
    if (std::find(labelled.begin(), labelled.end(), i) != labelled.end()) {
      o.erase(std::find(o.begin(), o.end(), i));
      o.insert(o.begin(), i);
    }
    (*reference)[i] = o.front();
  }
}

// Step 2 of RunReproject: the pose used for every frame (`used`, starting as the given ones),
// refined as options.refine says, and what the refinement of each frame came to.
std::vector<RefinementReport> RefinePoses(
    const ReprojectOptions& options, const std::vector<CaptureFrame>& frames,
    const std::vector<FrameData>& data, const std::vector<int>& labelled,
    const std::vector<int>& reference, const std::vector<Eigen::Matrix4d>& given, int jobs,
    std::vector<Eigen::Matrix4d>* used_out, std::vector<std::string>* warnings) {
  const int n = static_cast<int>(frames.size());
  std::vector<Eigen::Matrix4d>& used = *used_out;
  std::vector<RefinementReport> refinement(n);
  if (options.refine == RefineMode::kPairwise) {
    ParallelFor(n, jobs, [&](size_t i) {
      if (reference[i] == static_cast<int>(i)) return;
      RefinementReport& r = refinement[i];
      const int l = reference[i];
      r.attempted = true;
      r.icp = RefinePose(*data[l].cloud, *data[i].cloud, InverseRigid(given[l]) * given[i],
                         options.icp_options);
      if (!r.icp.converged || !r.icp.accepted) {
        r.reason =
            "rejected: " + (r.icp.message.empty() ? std::string("ICP failed") : r.icp.message);
        r.agreement_before = r.agreement_after = DepthAgreementShare(
            data[l], data[i], InverseRigid(given[l]) * given[i], options.propagation);
        return;
      }
      DecideRefinement(data[l], data[i], given[l], given[i], given[l] * r.icp.refined,
                       options.propagation, &r, &used[i]);
    });
  } else if (options.refine == RefineMode::kGlobal) {
    std::vector<IcpResult> icp_to_ref(n);
    const std::vector<Eigen::Matrix4d> solved =
        RefineGlobal(frames, data, labelled, reference, options, jobs, &icp_to_ref, warnings);
    // The anchor (first labelled frame) keeps its pose; every other frame, labelled ones
    // included, keeps its solved pose only if agreement with its reference improves.
    ParallelFor(n, jobs, [&](size_t i) {
      RefinementReport& r = refinement[i];
      r.icp = icp_to_ref[i];
      if (static_cast<int>(i) == labelled.front()) return;
      r.attempted = true;
      const int l = reference[i] == static_cast<int>(i) ? labelled.front() : reference[i];
      DecideRefinement(data[l], data[i], solved[l], given[i], solved[i], options.propagation, &r,
                       &used[i]);
      if (r.accepted) r.reason = "global " + r.reason;
    });
    // A labelled frame whose pose changed is the reference of others: re-check them with the
    // pose actually used for it.
    for (int i = 0; i < n; ++i) {
      const int l = reference[i];
      if (l == i || !refinement[i].accepted || used[l] == solved[l]) continue;
      DecideRefinement(data[l], data[i], used[l], given[i], solved[i], options.propagation,
                       &refinement[i], &used[i]);
    }
  }
  return refinement;
}

// A frame with its propagated labels, as a view of the --hdf5 scene file.
ViewRecord PropagatedView(const FrameData& frame, const Eigen::Matrix4d& world_from_cam,
                          const LabelSet& labels) {
  ViewRecord v;
  v.intrinsics = frame.images.intrinsics;
  // Capture poses are accepted to 1e-3 (real pose files); a scene file holds exact ones.
  v.world_from_cam = NearestRigidPose(world_from_cam);
  v.rgb = frame.images.rgb;
  v.depth = frame.images.depth_m;
  if (!labels.material.empty()) v.material = labels.material;
  if (!labels.suction.empty()) v.labels_u8["suction"] = labels.suction;
  if (!labels.finger.empty()) v.labels_u8["finger"] = labels.finger;
  if (!labels.finger_angles.empty()) v.labels_u16["finger_angles"] = labels.finger_angles;
  return v;
}

// Step 4: the report, the scene file and the image folder, each written whole or not at all.
void CommitOutputs(const ReprojectOptions& options, const std::string& staging,
                   const ReprojectReport& report, std::vector<ViewRecord>&& views) {
  const std::string json = ReportJson(report);
  if (options.write_images) {
    WriteFileAtomic((fs::path(staging) / "config.yaml").string(), report.config_yaml);
    if (options.report_path.empty())
      WriteFileAtomic((fs::path(staging) / "report.json").string(), json);
  }
  if (!options.hdf5_path.empty()) {
    SceneRecord scene;
    scene.generator_version = std::string("bingrasp-reproject ") + BingraspVersion();
    scene.git_sha = BingraspGitSha();
    scene.config_yaml = report.config_yaml;
    scene.manifest_path = options.capture_dir;
    scene.views = std::move(views);
    WriteScene(options.hdf5_path, scene);
  }
  if (!options.report_path.empty()) WriteFileAtomic(options.report_path, json);
  if (options.write_images) CommitStagingFolder(staging, options.out_dir);
}

}  // namespace

ReprojectReport RunReproject(const ReprojectOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  ReprojectReport report;
  CaptureDescription capture = DescribeCapture(options.capture_dir);
  if (options.depth_scale > 0) capture.depth_scale = options.depth_scale;
  const std::vector<CaptureFrame> frames = ListCaptureFrames(capture);
  const int n = static_cast<int>(frames.size());
  report.capture_dir = options.capture_dir;
  report.capture_source = capture.source;
  report.refine_mode = RefineName(options.refine);

  const std::vector<LabelGroup> groups = GroupLabels(options, frames);
  std::vector<int> labelled;
  for (const LabelGroup& g : groups) labelled.push_back(g.frame);
  for (int l : labelled) report.labelled_frames.push_back(frames[l].name);
  const LabelMeOptions label_me = options.label_names_file.empty()
                                      ? LabelMeOptions{}
                                      : LabelMeOptions::FromFile(options.label_names_file);
  std::vector<FrameData> data(n);
  std::vector<LabelSet> hand_of_frame(n);
  for (const LabelGroup& g : groups) {
    data[g.frame].images = LoadFrameImages(frames[g.frame], capture);
    if (PixelsWithDepth(data[g.frame].images.depth_m) == 0) {
      throw InputError(frames[g.frame].depth_path + ": the labelled frame '" +
                       frames[g.frame].name +
                       "' has no pixel with depth (every value is 0 or marked invalid): its "
                       "labels cannot be spread to other frames");
    }
    hand_of_frame[g.frame] =
        LoadHandLabel(g.specs, data[g.frame].images.intrinsics.width,
                      data[g.frame].images.intrinsics.height, label_me, &report.warnings);
  }
  report.config_yaml = ResolvedConfigYaml(options, report.labelled_frames, capture.depth_scale);
  const std::string staging = PrepareOutputs(options, &report.warnings);
  const int jobs = std::max(1, ResolveJobs(options.jobs));
  const bool refine = options.refine != RefineMode::kNone;

  try {
    ProgressLine progress("reproject", static_cast<long long>(2 * n));
    // 1. Every frame's images (and ICP cloud).
    std::atomic<long long> loaded{0};
    ParallelFor(n, jobs, [&](size_t i) {
      if (data[i].images.depth_m.empty()) data[i].images = LoadFrameImages(frames[i], capture);
      if (refine) data[i].cloud = std::make_unique<IcpCloud>(data[i].view(), options.icp_options);
      progress.Update(++loaded);
    });
    for (int i = 0; i < n; ++i) {
      if (PixelsWithDepth(data[i].images.depth_m) == 0) {
        report.warnings.push_back(frames[i].depth_path + ": frame '" + frames[i].name +
                                  "' has no pixel with depth (every value is 0 or marked "
                                  "invalid): it gets no labels");
      }
    }
    // 2. Poses. Each frame's reference: the nearest labelled frame by the given poses.
    std::vector<Eigen::Matrix4d> given(n);
    for (int i = 0; i < n; ++i) given[i] = frames[i].world_from_cam;
    std::vector<Eigen::Matrix4d> used = given;
    std::vector<int> reference;
    std::vector<std::vector<int>> order;
    OrderByDistance(given, labelled, &reference, &order);
    const auto tr = std::chrono::steady_clock::now();
    const std::vector<RefinementReport> refinement = RefinePoses(
        options, frames, data, labelled, reference, given, jobs, &used, &report.warnings);
    report.seconds_refine =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
    // 3. Hand labels of several frames fused in 3D, then every frame from its nearest views.
    const std::vector<LabelSet> fused =
        FuseHandLabels(data, labelled, hand_of_frame, used, options.propagation);
    std::vector<FrameReport> reports(n);
    const bool want_hdf5 = !options.hdf5_path.empty();
    std::vector<ViewRecord> views(want_hdf5 ? n : 0);
    ParallelFor(n, jobs, [&](size_t i) {
      FrameReport& fr = reports[i];
      fr.name = frames[i].name;
      fr.is_labelled = reference[i] == static_cast<int>(i);
      fr.reference = frames[reference[i]].name;
      fr.refinement = refinement[i];
      fr.world_from_cam = used[i];
      Propagated p =
          PropagateFromAll(data, order[i], fused, used, static_cast<int>(i), options.propagation);
      if (fr.is_labelled) {
        // The labelled frame keeps its (fused) hand label everywhere, depth or not.
        p.labels = fused[i];
        p.labelled_pixels = p.stats.pixels;
      }
      fr.stats = p.stats;
      fr.labelled_pixels = p.labelled_pixels;
      if (!p.labels.suction.empty()) fr.class_pixels["suction"] = CountClasses(p.labels.suction);
      if (!p.labels.finger.empty()) fr.class_pixels["finger"] = CountClasses(p.labels.finger);
      if (!p.labels.material.empty()) fr.class_pixels["material"] = CountClasses(p.labels.material);
      if (options.write_images) {
        WriteFrameOutputs((fs::path(staging) / frames[i].name).string(), p.labels,
                          data[i].images.rgb);
      }
      if (want_hdf5) views[i] = PropagatedView(data[i], used[i], p.labels);
    });
    progress.Update(2 * n);
    progress.Finish();
    report.frames = std::move(reports);
    for (const FrameReport& fr : report.frames) {
      if (fr.refinement.attempted && !fr.refinement.accepted) {
        report.warnings.push_back("frame " + fr.name + ": refinement " + fr.refinement.reason);
      }
    }
    report.seconds_total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CommitOutputs(options, staging, report, std::move(views));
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
  j["labelled_frames"] = r.labelled_frames;
  j["labelled_frame"] = r.labelled_frames.empty() ? "" : r.labelled_frames.front();
  j["refine"] = r.refine_mode;
  j["config"] = r.config_yaml;
  j["seconds_total"] = r.seconds_total;
  j["seconds_refine"] = r.seconds_refine;
  j["warnings"] = r.warnings;
  nlohmann::json frames = nlohmann::json::array();
  double sum_labelled = 0, sum_agree = 0, sum_cover = 0;
  int targets = 0, accepted = 0, rejected = 0;
  for (const FrameReport& f : r.frames) {
    nlohmann::json fj = StatsJson(f);
    fj["frame"] = f.name;
    fj["role"] = f.is_labelled ? "labelled" : "target";
    fj["reference"] = f.reference;
    std::vector<double> pose(16);
    for (int k = 0; k < 16; ++k) pose[k] = f.world_from_cam(k / 4, k % 4);
    fj["world_from_cam"] = pose;
    const RefinementReport& rr = f.refinement;
    nlohmann::json ref;
    ref["attempted"] = rr.attempted;
    if (rr.attempted) {
      ref["accepted"] = rr.accepted;
      ref["reason"] = rr.reason;
      ref["correction_m"] = rr.correction_m;
      ref["correction_deg"] = rr.correction_deg;
      ref["depth_agreement_share_before"] = rr.agreement_before;
      ref["depth_agreement_share_after"] = rr.agreement_after;
      accepted += rr.accepted;
      rejected += !rr.accepted;
    }
    if (rr.icp.attempted) {
      ref["icp"] = {{"converged", rr.icp.converged},
                    {"points_used", rr.icp.points},
                    {"labelled_points_used", rr.icp.labelled_points},
                    {"correspondences", rr.icp.correspondences},
                    {"inlier_share", rr.icp.inlier_share},
                    {"inlier_rms_m", rr.icp.rms_m},
                    {"correction_m", rr.icp.correction_m},
                    {"correction_deg", rr.icp.correction_deg},
                    {"within_bounds", rr.icp.accepted},
                    {"message", rr.icp.message}};
    }
    fj["refinement"] = ref;
    frames.push_back(fj);
    if (!f.is_labelled) {
      ++targets;
      sum_labelled += Share(f.labelled_pixels, f.stats.pixels);
      sum_agree += Share(f.stats.agreed, f.stats.compared);
      sum_cover += Share(f.stats.covered, f.stats.labelled_surface);
    }
  }
  j["frames"] = frames;
  j["summary"] = {{"frames", r.frames.size()},
                  {"target_frames", targets},
                  {"mean_labelled_share", targets ? sum_labelled / targets : 0.0},
                  {"mean_coverage_share", targets ? sum_cover / targets : 0.0},
                  {"mean_depth_agreement_share", targets ? sum_agree / targets : 0.0},
                  {"refinement_accepted", accepted},
                  {"refinement_rejected", rejected},
                  {"warnings", r.warnings.size()}};
  return j.dump(2) + "\n";
}

void PrintReportTable(const ReprojectReport& r, std::ostream& out) {
  char line[400];
  std::string labelled;
  for (const std::string& s : r.labelled_frames) labelled += (labelled.empty() ? "" : ", ") + s;
  out << "labelled: " << labelled << "   capture: " << r.capture_dir << " (" << r.capture_source
      << ")   refine: " << r.refine_mode << "\n";
  std::snprintf(line, sizeof line, "%-14s %7s %7s %7s %7s %7s %7s %8s %7s %7s %7s %6s  %s\n",
                "frame", "cover", "agree", "normal", "label", "occl", "before", "icp_pts", "rms_mm",
                "corr_mm", "corr_dg", "", "refinement");
  out << line;
  auto pct = [](int64_t a, int64_t b) { return 100.0 * Share(a, b); };
  for (const FrameReport& f : r.frames) {
    const PropagationStats& s = f.stats;
    const RefinementReport& rr = f.refinement;
    char before[32] = "-", pts[32] = "-", rms[32] = "-", cm[32] = "-", cd[32] = "-";
    if (rr.attempted) std::snprintf(before, sizeof before, "%.1f%%", 100 * rr.agreement_before);
    if (rr.icp.converged) {
      std::snprintf(pts, sizeof pts, "%d", rr.icp.points);
      std::snprintf(rms, sizeof rms, "%.2f", rr.icp.rms_m * 1000);
    }
    if (rr.attempted) {
      std::snprintf(cm, sizeof cm, "%.1f", rr.correction_m * 1000);
      std::snprintf(cd, sizeof cd, "%.2f", rr.correction_deg);
    }
    std::string what = f.is_labelled ? "(hand label)" : rr.attempted ? rr.reason : "-";
    if (what.size() > 60) what = what.substr(0, 57) + "...";
    std::snprintf(line, sizeof line,
                  "%-14s %6.1f%% %6.1f%% %6.1f%% %6.1f%% %6.1f%% %7s %8s %7s %7s %7s %6s  %s\n",
                  f.name.c_str(), pct(s.covered, s.labelled_surface), pct(s.agreed, s.compared),
                  pct(s.labelled, s.agreed), pct(f.labelled_pixels, s.pixels),
                  pct(s.occluded, s.pixels), before, pts, rms, cm, cd,
                  rr.attempted ? (rr.accepted ? "used" : "kept") : "", what.c_str());
    out << line;
  }
  out << "cover = share of the reference (nearest labelled) frame's pixels with depth that this "
         "frame sees; agree = depth within tau among co-visible pixels (no normal test); "
         "normal = share of those passing the normal test; label = pixels given a label; "
         "occl = depth or normal disagrees; before = agree with the given pose; icp_pts = ICP "
         "target points (finest voxel); rms = ICP inlier point-to-plane RMS; corr = refined vs "
         "given pose; used/kept = refined / given pose used\n";
  std::snprintf(line, sizeof line, "total %.2f s (refinement %.2f s)\n", r.seconds_total,
                r.seconds_refine);
  out << line;
}

}  // namespace bingrasp
