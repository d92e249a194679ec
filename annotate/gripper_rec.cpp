// Gripper type `rec` (ReC-Gripper-like, DESIGN.md "Gripper model"): a suction cup on a
// reciprocating rod between two parallel box fingers that turn by 90 deg about their long
// axes (f_rot), under a box housing whose flat side faces +y.
#include "annotate/gripper.h"
#include "annotate/gripper_geometry.h"

namespace bingrasp {
namespace {

class RecGripperGeometry : public GripperGeometry {
 public:
  std::vector<SweptPart> SuctionSweep(const GripperModel& g, bool fingers_rotated,
                                      bool cup_only) const override {
    const SuctionCupModel& s = g.suction;
    const FingerModel& f = g.finger;
    const HousingModel& h = g.housing;
    const double standoff = s.standoff_m;
    const double e = kSweepContactEps_m;
    const double finger_base_z = -(s.stroke_m + f.length_m);
    std::vector<SweptPart> parts;
    auto box = [&](double x0, double x1, double y0, double y1, double z_rear, double z_front) {
      SweptPart part;
      part.shape = SweptPart::Shape::kBox;
      part.min = Eigen::Vector2d(x0 + e, y0 + e);
      part.max = Eigen::Vector2d(x1 - e, y1 - e);
      part.z0 = z_rear - standoff;
      part.z1 = z_front - e;
      if (part.z1 > part.z0 && (part.max.array() > part.min.array()).all()) parts.push_back(part);
    };
    auto disc = [&](double radius, double z_rear, double z_front) {
      SweptPart part;
      part.shape = SweptPart::Shape::kDisc;
      part.radius = radius - e;
      part.z0 = z_rear - standoff;
      part.z1 = z_front - e;
      if (part.z1 > part.z0 && part.radius > 0) parts.push_back(part);
    };
    // Likeliest collisions first: the cup and the fingers reach furthest.
    disc(s.cup_radius_m, -s.cup_height_m, -s.seal_tolerance_m);
    if (cup_only) return parts;
    // f_rot turns each finger about its own long axis: its footprint's sides swap.
    const double fx = fingers_rotated ? f.width_m : f.thickness_m;
    const double fy = fingers_rotated ? f.thickness_m : f.width_m;
    const double inner = f.max_opening_m / 2;
    box(inner, inner + fx, -fy / 2, fy / 2, finger_base_z, -s.stroke_m);
    box(-inner - fx, -inner, -fy / 2, fy / 2, finger_base_z, -s.stroke_m);
    disc(s.rod_radius_m, finger_base_z, -s.cup_height_m);
    box(-h.size_x_m / 2, h.size_x_m / 2, h.flat_side_offset_m - h.size_y_m, h.flat_side_offset_m,
        finger_base_z - h.height_m, finger_base_z);
    return parts;
  }

  JawShape Jaws(const GripperModel& g) const override {
    JawShape jaws;
    jaws.max_opening_m = g.finger.max_opening_m;
    jaws.thickness_m = g.finger.thickness_m;
    jaws.width_m = g.finger.width_m;
    jaws.length_m = g.finger.length_m;
    return jaws;
  }
};

}  // namespace

std::unique_ptr<GripperGeometry> MakeRecGripperGeometry() {
  return std::make_unique<RecGripperGeometry>();
}

}  // namespace bingrasp
