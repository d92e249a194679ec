// Gripper geometry: the shapes a gripper type's parts sweep (cup, rod, fingers, housing),
// built from the physical parameters of the gripper file (gripper.h). The labelers ask the
// geometry of `gripper.type` for them, so a new gripper type is a new geometry, not a fork
// of suction.cpp and finger.cpp.
//
// How to add a gripper type (one file + one registry line):
//   1. Write annotate/gripper_<name>.cpp holding a class derived from GripperGeometry that
//      builds its swept solids (sweep.h: boxes and discs extruded along the approach) and
//      its jaw shape from a GripperModel, and a factory
//        std::unique_ptr<GripperGeometry> MakeNameGripperGeometry();
//      declared at the end of this header.
//   2. Add one line to the built-in table in annotate/gripper_geometry.cpp:
//        {"name", "one line saying what it looks like", MakeNameGripperGeometry},
//   Code outside the library (a plug-in, a test) registers with one static line instead:
//        static GripperTypeRegistration reg{{"name", "what it is", MakeNameGripperGeometry}};
// A gripper file then says `type: name`; the labels record it with the rest of the gripper.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "annotate/sweep.h"

namespace bingrasp {

struct GripperModel;

// Swept solids stay this far inside part boundaries and short of the cup plane, so a surface
// exactly flush with a part's face is contact, not collision.
constexpr double kSweepContactEps_m = 1e-4;

// The two parallel jaws of a finger grasp, as the finger labeler sweeps them.
struct JawShape {
  double max_opening_m = 0.0;  // inner distance between open jaws
  double thickness_m = 0.0;    // jaw size along the closing direction
  double width_m = 0.0;        // jaw size across it
  double length_m = 0.0;       // jaw length below the housing
};

class GripperGeometry {
 public:
  virtual ~GripperGeometry() = default;
  // The solids the gripper sweeps in a suction grasp from the standoff (gripper.suction.
  // standoff_m) to the contact, gripper frame (gripper.h), inset by kSweepContactEps_m:
  // fingers in f_dft, or turned by 90 deg (f_rot) when `fingers_rotated`; `cup_only`: the
  // cup alone, which stops seal_tolerance_m short of the cup plane (the seal test owns it).
  virtual std::vector<SweptPart> SuctionSweep(const GripperModel& gripper, bool fingers_rotated,
                                              bool cup_only) const = 0;
  virtual JawShape Jaws(const GripperModel& gripper) const = 0;
};

using GripperGeometryFactory = std::unique_ptr<GripperGeometry> (*)();

struct GripperTypeInfo {
  std::string name;
  std::string description;
  GripperGeometryFactory make = nullptr;
};

// Built-in gripper types (rec) and any registered since, in that order.
std::vector<GripperTypeInfo> GripperTypes();
std::vector<std::string> GripperTypeNames();
// Adds a gripper type; throws WorkError if the name is taken.
void RegisterGripperType(const GripperTypeInfo& info);
struct GripperTypeRegistration {
  explicit GripperTypeRegistration(const GripperTypeInfo& info) { RegisterGripperType(info); }
};
// The geometry of gripper.type; throws InputError naming the known types when none fits.
std::unique_ptr<GripperGeometry> MakeGripperGeometry(const GripperModel& gripper);

// ---- the built-in gripper types (gripper_geometry.cpp lists them) ----
std::unique_ptr<GripperGeometry> MakeRecGripperGeometry();

}  // namespace bingrasp
