// Sensor profile `none`: the exact depth, bit for bit (depth == depth_gt).
#include "gen/sensor.h"
#include "gen/sensor_profile.h"

namespace bingrasp {
namespace {

class NoneProfile : public SensorProfileBase<NoneProfile> {
 public:
  void Declare(OptionTable*) override {}
  bool has_parameters() const override { return false; }
  void Apply(const SensorFrame& frame, Raster<float>* depth) const override {
    *depth = *frame.in->depth_gt;
  }
};

}  // namespace

std::unique_ptr<SensorProfile> MakeNoneProfile() { return std::make_unique<NoneProfile>(); }

}  // namespace bingrasp
