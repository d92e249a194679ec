#include "formats/labels.h"

#include <cmath>
#include <map>
#include <mutex>

namespace bingrasp {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double AngleBinCentreRad(int k) { return -kPi / 2 + kAngleBinWidthRad * k; }

double WrapGraspAngleRad(double theta_rad) {
  double t = std::fmod(theta_rad + kPi / 2, kPi);
  if (t < 0) t += kPi;
  // fmod can return exactly pi after the addition for tiny negative inputs.
  if (t >= kPi) t -= kPi;
  return t - kPi / 2;
}

int AngleBinOfRad(double theta_rad) {
  // Bin k covers [theta_k - w/2, theta_k + w/2); shifting by half a bin makes it a floor.
  const double t = WrapGraspAngleRad(theta_rad) + kPi / 2 + kAngleBinWidthRad / 2;
  int k = static_cast<int>(std::floor(t / kAngleBinWidthRad));
  return ((k % kNumAngleBins) + kNumAngleBins) % kNumAngleBins;
}

std::vector<LabelClass> GraspLabelClasses() {
  return {{kLabelBackground, "background"},
          {kLabelSuccess, "success"},
          {kLabelFailure, "failure"},
          {kLabelIgnore, "ignore"}};
}
std::vector<LabelClass> SuctionModeLabelClasses() {
  return {{kSuctionModeNone, "none"},
          {kSuctionModePlain, "plain"},
          {kSuctionModeAvoidance, "avoidance"}};
}
std::vector<LabelClass> FingerPushLabelClasses() { return {{0, "none"}, {1, "push"}}; }
std::vector<LabelClass> RegionLabelClasses() {
  return {{kRegionInterior, "interior"},
          {kRegionEdge, "edge"},
          {kRegionCorner, "corner"},
          {kLabelIgnore, "outside"}};
}
std::vector<LabelClass> MaterialMapClasses() {
  return {{static_cast<int>(MaterialClass::kOther), "other"},
          {static_cast<int>(MaterialClass::kMetallic), "metallic"},
          {static_cast<int>(MaterialClass::kTransparent), "transparent"},
          {kMaterialNone, "none"}};
}

namespace {
struct MapClassTable {
  std::mutex mutex;
  std::map<std::string, std::vector<LabelClass>> registered;
};
MapClassTable& Registered() {
  static MapClassTable table;
  return table;
}
}  // namespace

std::vector<LabelClass> MapClasses(const std::string& map) {
  if (map == "suction" || map == "finger") return GraspLabelClasses();
  if (map == "suction_mode") return SuctionModeLabelClasses();
  if (map == "finger_push") return FingerPushLabelClasses();
  if (map == "region") return RegionLabelClasses();
  if (map == "material") return MaterialMapClasses();
  MapClassTable& t = Registered();
  std::lock_guard<std::mutex> lock(t.mutex);
  const auto it = t.registered.find(map);
  return it == t.registered.end() ? std::vector<LabelClass>{} : it->second;
}

void RegisterMapClasses(const std::string& map, const std::vector<LabelClass>& classes) {
  MapClassTable& t = Registered();
  std::lock_guard<std::mutex> lock(t.mutex);
  t.registered[map] = classes;
}

std::string ClassNameOf(const std::vector<LabelClass>& classes, int value) {
  for (const LabelClass& c : classes) {
    if (c.value == value) return c.name;
  }
  return std::to_string(value);
}

}  // namespace bingrasp
