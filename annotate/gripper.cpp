#include "annotate/gripper.h"

#include <cmath>
#include <sstream>

#include "annotate/gripper_geometry.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"

namespace bingrasp {
void SuctionCupModel::Declare(OptionTable* t) {
  t->Add("cup_radius_m", &cup_radius_m, "lip radius (SuctionNet: 1 cm ring)").Range(0.001, 0.1);
  t->Add("ring_points", &ring_points, "samples on the lip ring (SuctionNet: 72-gon)")
      .Range(8, 1024);
  t->Add("inner_rings", &inner_rings, "extra concentric rings probing for holes and bumps")
      .Range(0, 16);
  t->Add("seal_tolerance_m", &seal_tolerance_m, "max lip deviation from the cup plane")
      .Range(1e-5, 0.05);
  t->Add("vacuum_pressure_pa", &vacuum_pressure_pa, "pressure difference; force = p pi r^2")
      .Range(1.0, 101325.0);
  t->Add("lip_friction", &lip_friction, "cup-surface Coulomb coefficient").Range(0.0, 5.0);
  t->Add("max_approach_angle_deg", &max_approach_angle_deg,
         "between the approach (-n) and the reference axis")
      .Range(0.0, 90.0);
  t->Add("stroke_m", &stroke_m, "how far s_out extends the cup past the fingertips")
      .Range(0.0, 0.5);
  t->Add("cup_height_m", &cup_height_m, "bellows height").Range(0.001, 0.2);
  t->Add("rod_radius_m", &rod_radius_m, "reciprocating rod behind the cup").Range(0.0005, 0.1);
  t->Add("standoff_m", &standoff_m, "the approach starts this far from the contact")
      .Range(0.0, 1.0);
}

void FingerModel::Declare(OptionTable* t) {
  t->Add("max_opening_m", &max_opening_m, "inner distance between open jaws (2F-85: 85 mm)")
      .Range(0.005, 0.5);
  t->Add("min_opening_m", &min_opening_m, "narrowest grip that still holds").Range(0.0, 0.5);
  t->Add("width_m", &width_m, "finger size across the closing direction").Range(0.001, 0.2);
  t->Add("thickness_m", &thickness_m, "finger size along the closing direction").Range(0.001, 0.1);
  t->Add("length_m", &length_m, "finger length below the housing").Range(0.005, 0.5);
  t->Add("friction", &friction, "pad Coulomb coefficient (friction cone atan mu)").Range(0.0, 5.0);
  t->Add("grip_force_n", &grip_force_n, "squeezing force per finger").Range(0.01, 10000.0);
  t->Add("grasp_depths_m", &grasp_depths_m, "grasp depths below the surface")
      .Range(0.0, 0.5)
      .MinSize(1);
  t->Rule(
      "min_opening_m", [this] { return min_opening_m <= max_opening_m; },
      "must not exceed max_opening_m");
  t->Rule(
      "grasp_depths_m",
      [this] {
        for (double d : grasp_depths_m) {
          if (d > length_m) return false;
        }
        return true;
      },
      "every depth must be within the finger length (length_m)");
}

void HousingModel::Declare(OptionTable* t) {
  t->Add("size_x_m", &size_x_m, "along the f_dft closing direction").Range(0.01, 1.0);
  t->Add("size_y_m", &size_y_m, "across it").Range(0.01, 1.0);
  t->Add("height_m", &height_m, "along the approach axis, above the fingers' base")
      .Range(0.01, 2.0);
  t->Add("flat_side_offset_m", &flat_side_offset_m,
         "distance from the cup axis to the flat (+y) side")
      .Range(0.0, 1.0);
}

void GripperModel::Declare(OptionTable* t) {
  t->Add("name", &name, "gripper name (recorded with the labels)");
  t->Add("type", &type, "gripper geometry: the shapes its parts sweep (gripper_geometry.h)")
      .Choices(GripperTypeNames());
  t->Rule(
      "name", [this] { return !name.empty(); }, "expected a non-empty gripper name");
  // A gripper file describes the whole gripper: a missing section is not silently default.
  suction.Declare(&t->Section("suction", "the suction cup", true));
  finger.Declare(&t->Section("finger", "the two parallel fingers", true));
  housing.Declare(&t->Section("housing", "the housing above the fingers", true));
  t->Rule(
      "suction.cup_height_m",
      [this] { return suction.cup_height_m <= suction.stroke_m + finger.length_m; },
      "the cup must fit between the lip and the housing "
      "(cup_height_m <= stroke_m + finger.length_m)");
  t->Rule(
      "housing.flat_side_offset_m",
      [this] {
        return housing.flat_side_offset_m >= suction.cup_radius_m &&
               housing.flat_side_offset_m <= housing.size_y_m;
      },
      "expected a value in [suction.cup_radius_m, size_y_m]");
}

void GripperModel::Check() const { CheckOptions(*this, "gripper"); }
void GripperModel::Write(ConfigWriter* out) const { WriteOptions(*this, out); }

GripperModel GripperFromConfig(const ConfigMap& root) { return ReadOptions<GripperModel>(root); }

GripperModel LoadGripper(const std::string& path) {
  return GripperFromConfig(ConfigMap::LoadFile(path));
}

}  // namespace bingrasp
