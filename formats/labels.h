// Label classes, material classes and the finger angle bins (DESIGN.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bingrasp {

// Values of every uint8 label map.
constexpr uint8_t kLabelBackground = 0;
constexpr uint8_t kLabelSuccess = 1;
constexpr uint8_t kLabelFailure = 2;
constexpr uint8_t kLabelIgnore = 255;

// Material classes (object table, material map). 255 in the material map = no object.
enum class MaterialClass : uint8_t { kOther = 0, kMetallic = 1, kTransparent = 2 };
constexpr uint8_t kMaterialNone = 255;

// labels/region values (bin frame).
constexpr uint8_t kRegionInterior = 0;
constexpr uint8_t kRegionEdge = 1;
constexpr uint8_t kRegionCorner = 2;

// labels/suction_mode values.
constexpr uint8_t kSuctionModeNone = 0;
constexpr uint8_t kSuctionModePlain = 1;
constexpr uint8_t kSuctionModeAvoidance = 2;

// Finger angle bins: bin k is centred on theta_k = -90 deg + 15 deg * k, covers +-7.5 deg;
// theta is the image direction in which the jaws close, from +u towards +v.
constexpr int kNumAngleBins = 12;
constexpr double kAngleBinWidthRad = 3.14159265358979323846 / kNumAngleBins;

// Centre of bin k in radians, in [-pi/2, pi/2).
double AngleBinCentreRad(int k);
// Bin of an image direction angle (any value; wrapped modulo pi first).
int AngleBinOfRad(double theta_rad);
// Wraps an angle to [-pi/2, pi/2) (a grasp and its 180 deg twin are the same grasp).
double WrapGraspAngleRad(double theta_rad);

// One class of a class map: its stored value and its name in reports, previews and diffs.
struct LabelClass {
  int value = 0;
  std::string name;
};
// The classes of the built-in maps, in value order (DESIGN.md):
std::vector<LabelClass> GraspLabelClasses();        // labels/suction, labels/finger
std::vector<LabelClass> SuctionModeLabelClasses();  // labels/suction_mode
std::vector<LabelClass> FingerPushLabelClasses();   // labels/finger_push
std::vector<LabelClass> RegionLabelClasses();       // labels/region
std::vector<LabelClass> MaterialMapClasses();       // the material map (255 = no object)
// The classes of label map `map` ("suction", "region", ...; "material" for the material
// map): the built-in maps' above, and those of labelers registered at run time
// (annotate/labeler.h registers each of its maps here, so formats' previews, diffs and
// dataset summaries name them too); empty when the map is unknown or not a class map.
std::vector<LabelClass> MapClasses(const std::string& map);
// Records the classes of a labeler's map (thread-safe); a built-in map keeps its own.
void RegisterMapClasses(const std::string& map, const std::vector<LabelClass>& classes);
// The name of `value` among `classes`, else the number as text.
std::string ClassNameOf(const std::vector<LabelClass>& classes, int value);

}  // namespace bingrasp
