// The gripper type registry (see gripper_geometry.h for how to add a gripper type).
#include "annotate/gripper_geometry.h"

#include "annotate/gripper.h"
#include "formats/error.h"
#include "formats/options.h"
#include "formats/registry.h"

namespace bingrasp {
namespace {

NamedRegistry<GripperTypeInfo>& Registry() {
  // One line per built-in gripper type.
  static NamedRegistry<GripperTypeInfo> registry(
      "gripper type",
      {
          {"rec",
           "ReC-Gripper-like: suction cup on a rod between two parallel fingers, box housing "
           "with one flat side",
           MakeRecGripperGeometry},
      });
  return registry;
}

}  // namespace

std::vector<GripperTypeInfo> GripperTypes() { return Registry().All(); }
std::vector<std::string> GripperTypeNames() { return Registry().Names(); }
void RegisterGripperType(const GripperTypeInfo& info) { Registry().Add(info); }

std::unique_ptr<GripperGeometry> MakeGripperGeometry(const GripperModel& gripper) {
  const auto info = Registry().Find(gripper.type);
  if (info) return info->make();
  throw InputError("gripper.type: " + ExpectedOneOf(GripperTypeNames(), gripper.type));
}

}  // namespace bingrasp
