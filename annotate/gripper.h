// The multi-functional gripper (ReC-Gripper-like, DESIGN.md "Gripper model"): a suction
// cup on a reciprocating rod between two parallel fingers that can rotate by 90 deg.
// Every field has a unit in its name; defaults are the values of samples/gripper.yaml.
//
// Gripper frame (used by collision checks): origin at the cup lip centre when the cup is
// extended (s_out); +z along the approach (towards the object); +x the finger closing
// direction in f_dft; the housing's flat side faces +y.
#pragma once

#include <string>
#include <vector>

namespace bingrasp {

class ConfigMap;
class ConfigWriter;
class OptionTable;

struct SuctionCupModel {
  double cup_radius_m = 0.010;           // lip radius (SuctionNet: 1 cm ring)
  int ring_points = 72;                  // samples on the lip ring (SuctionNet: 72-gon)
  int inner_rings = 3;                   // extra concentric rings probing for holes/bumps
  double seal_tolerance_m = 0.003;       // max lip deviation from the cup plane
  double vacuum_pressure_pa = 60000.0;   // pressure difference; force = p * pi r^2
  double lip_friction = 0.5;             // cup-surface Coulomb coefficient
  double max_approach_angle_deg = 60.0;  // between approach (-n) and the reference axis
  double stroke_m = 0.040;               // how far s_out extends the cup past the fingertips
  double cup_height_m = 0.015;           // bellows height (cylinder of cup_radius_m)
  double rod_radius_m = 0.006;           // reciprocating rod behind the cup
  double standoff_m = 0.10;              // approach starts this far from the contact
  void Declare(OptionTable* table);      // the one declaration of every key (gripper.cpp)
};

struct FingerModel {
  double max_opening_m = 0.085;  // inner distance between open jaws (Robotiq 2F-85: 85 mm)
  double min_opening_m = 0.002;  // narrowest grip that still holds
  double width_m = 0.020;        // finger size across the closing direction
  double thickness_m = 0.008;    // finger size along the closing direction
  double length_m = 0.045;       // finger length below the housing
  double friction = 0.5;         // finger pad Coulomb coefficient (friction cone atan mu)
  double grip_force_n = 40.0;    // squeezing force per finger
  std::vector<double> grasp_depths_m{0.005, 0.010, 0.020, 0.030};  // below the surface
  void Declare(OptionTable* table);
};

struct HousingModel {
  double size_x_m = 0.110;            // along the f_dft closing direction
  double size_y_m = 0.070;            // across it
  double height_m = 0.120;            // along the approach axis, above the fingers' base
  double flat_side_offset_m = 0.020;  // distance from the cup axis to the flat (+y) side
  void Declare(OptionTable* table);
};

struct GripperModel {
  std::string name = "rec-gripper-default";
  // The shapes its parts sweep (annotate/gripper_geometry.h); the sections below hold the
  // physical parameters they are built from.
  std::string type = "rec";
  SuctionCupModel suction;
  FingerModel finger;
  HousingModel housing;

  void Declare(OptionTable* table);
  // Throws InputError naming the key when a value is out of its physical range.
  void Check() const;
  void Write(ConfigWriter* out) const;
};

// Loads a gripper YAML file (strict: unknown keys are errors naming file, line and key).
GripperModel LoadGripper(const std::string& path);
GripperModel GripperFromConfig(const ConfigMap& root);

}  // namespace bingrasp
