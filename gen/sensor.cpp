#include "gen/sensor.h"

#include <algorithm>
#include <string>

#include "formats/error.h"
#include "formats/options.h"
#include "gen/sensor_profile.h"

namespace bingrasp {

SensorOptions::SensorOptions() = default;
SensorOptions::~SensorOptions() = default;
SensorOptions::SensorOptions(const SensorOptions& o)
    : profile(o.profile),
      model_(o.model_ ? o.model_->Clone() : nullptr),
      model_profile_(o.model_profile_) {}
SensorOptions& SensorOptions::operator=(const SensorOptions& o) {
  if (this != &o) *this = SensorOptions(o);
  return *this;
}
SensorOptions::SensorOptions(SensorOptions&&) noexcept = default;
SensorOptions& SensorOptions::operator=(SensorOptions&&) noexcept = default;

SensorProfile* SensorOptions::ModelIfKnown() {
  if (!model_ || model_profile_ != profile) {
    model_ = MakeSensorProfile(profile);
    model_profile_ = profile;
  }
  return model_.get();
}

SensorProfile& SensorOptions::model() {
  SensorProfile* m = ModelIfKnown();
  if (m == nullptr)
    throw InputError("sensor.profile: " + ExpectedOneOf(SensorProfileNames(), profile));
  return *m;
}

std::unique_ptr<SensorProfile> SensorOptions::MakeModel() const {
  std::unique_ptr<SensorProfile> m =
      model_ && model_profile_ == profile ? model_->Clone() : MakeSensorProfile(profile);
  if (!m) throw InputError("sensor.profile: " + ExpectedOneOf(SensorProfileNames(), profile));
  return m;
}

void SensorOptions::Declare(OptionTable* t) {
  const std::vector<std::string> names = SensorProfileNames();
  t->Add("profile", &profile, "depth sensor model (none: depth == depth_gt)").Choices(names);
  SensorProfile* m = ModelIfKnown();
  if (m != nullptr && m->has_parameters()) {
    m->Declare(&t->Section(profile, SensorProfileDescription(profile)));
  }
  for (const std::string& other : names) {
    if (other == profile) continue;
    t->Refuse(other, "the block of sensor profile '" + other + "', but sensor.profile is '" +
                         profile +
                         "': only the chosen profile's block is read (remove it, or "
                         "set profile: " +
                         other + ")");
  }
}

SensorOptions SensorOptions::FromConfig(const ConfigMap& c) {
  SensorOptions defaults;
  if (c.Has("profile")) {
    // The profile decides which block is read, so an unknown one is the first error.
    defaults.profile = c.GetString("profile");
    const std::vector<std::string> names = SensorProfileNames();
    if (std::find(names.begin(), names.end(), defaults.profile) == names.end()) {
      c.Fail("profile", ExpectedOneOf(names, defaults.profile));
    }
  }
  return ReadOptions<SensorOptions>(c, defaults);
}

void SensorOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void SensorOptions::Check() const { CheckOptions(*this, "sensor"); }

std::string SensorOptions::Help(int indent) {
  std::string out = OptionsHelp<SensorOptions>(indent);  // profile and the default's block
  const std::string default_profile = SensorOptions().profile;
  for (const SensorProfileInfo& info : SensorProfiles()) {
    std::unique_ptr<SensorProfile> m = info.make();
    if (info.name == default_profile || !m->has_parameters()) continue;
    OptionTable table;
    m->Declare(&table.Section(info.name, info.description + " (with profile: " + info.name + ")"));
    out += table.Help(indent);
  }
  return out;
}

void ApplySensorFaults(const SensorOptions& o, const SensorInputs& in, uint64_t seed,
                       int64_t scene_index, int view_index, int threads, Raster<float>* depth) {
  const std::unique_ptr<SensorProfile> model = o.MakeModel();
  SensorFrame frame;
  frame.in = &in;
  frame.profile = o.profile;
  frame.seed = seed;
  frame.scene_index = scene_index;
  frame.view_index = view_index;
  frame.threads = threads;
  model->Apply(frame, depth);
}

}  // namespace bingrasp
