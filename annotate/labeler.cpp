// The labeler registry and the class tallies (see labeler.h for how to add a labeler).
#include "annotate/labeler.h"

#include <cstdio>

#include "formats/error.h"
#include "formats/labels.h"
#include "formats/registry.h"

namespace bingrasp {
namespace {

NamedRegistry<LabelerInfo>& Registry() {
  // One entry per built-in labeler, in the order they run by default.
  static NamedRegistry<LabelerInfo> registry(
      "labeler",
      {
          {"suction",
           "suction seal, wrench and collision (annotate/suction.h)",
           {{"suction", GraspLabelClasses()}, {"suction_mode", SuctionModeLabelClasses()}},
           MakeSuctionLabeler},
          {"finger",
           "two-finger grasps in 12 angle bins, and push (annotate/finger.h)",
           {{"finger", GraspLabelClasses()},
            {"finger_angles", {}},
            {"finger_push", FingerPushLabelClasses()}},
           MakeFingerLabeler},
          {"region",
           "bin region of every pixel (annotate/region.h)",
           {{"region", RegionLabelClasses()}},
           MakeRegionLabeler},
      });
  return registry;
}

}  // namespace

std::vector<LabelerInfo> Labelers() { return Registry().All(); }
std::vector<std::string> LabelerNames() { return Registry().Names(); }

void RegisterLabeler(const LabelerInfo& info) {
  for (const auto& l : Labelers()) {
    for (const auto& m : l.maps) {
      for (const auto& n : info.maps) {
        if (m.name == n.name) {
          throw WorkError("labeler '" + info.name + "': labels/" + n.name +
                          " is written by labeler '" + l.name + "' already");
        }
      }
    }
  }
  Registry().Add(info);
  // formats' previews, diffs and dataset summaries name its classes too.
  for (const auto& m : info.maps) {
    if (!m.classes.empty()) RegisterMapClasses(m.name, m.classes);
  }
}

std::unique_ptr<Labeler> MakeLabeler(const std::string& name) {
  const auto info = Registry().Find(name);
  return info ? info->make() : nullptr;
}

std::vector<LabelClass> LabelMapClasses(const std::string& map_name) {
  for (const auto& l : Labelers()) {
    for (const auto& m : l.maps) {
      if (m.name == map_name) return m.classes;
    }
  }
  return {};
}

void LabelTally::Add(const ViewRecord& view) {
  for (const auto& [name, raster] : view.labels_u8) {
    std::vector<long long>& counts = counts_[name];
    counts.resize(256, 0);
    for (uint8_t v : raster.data) ++counts[v];
  }
}

std::string LabelTally::Summary() const {
  std::string out;
  for (const auto& [name, counts] : counts_) {
    const std::vector<LabelClass> classes = LabelMapClasses(name);
    if (classes.empty()) continue;
    long long total = 0, named = 0;
    for (long long c : counts) total += c;
    std::string line = name + ":";
    char buf[96];
    for (size_t i = 0; i < classes.size(); ++i) {
      const long long c = counts[classes[i].value & 0xff];
      named += c;
      std::snprintf(buf, sizeof(buf), "%s %s %.2f%%", i ? "," : "", classes[i].name.c_str(),
                    total > 0 ? 100.0 * c / total : 0.0);
      line += buf;
    }
    if (named != total) {
      std::snprintf(buf, sizeof(buf), ", other values %.2f%%", 100.0 * (total - named) / total);
      line += buf;
    }
    out += line + "\n";
  }
  return out;
}

}  // namespace bingrasp
