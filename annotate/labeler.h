// Labelers: each writes some label maps (labels/...) and scores of a view from its exact
// geometry. The config chooses them by name: `annotate.labelers: [suction, finger, region]`.
//
// How to add a labeler (one file + one registry line):
//   1. Write annotate/<name>.cpp holding a class derived from Labeler whose Label() writes
//      its maps into view->labels_u8 / labels_u16 / scores (use ctx.surface for what lies
//      under each pixel, ctx.gripper and ctx.options for parameters), and a factory
//        std::unique_ptr<Labeler> MakeNameLabeler();
//      declared at the end of this header.
//   2. Add one line to the built-in table in annotate/labeler.cpp, with the maps it writes and
//      each map's class names:
//        {"name", "what it labels", {{"name", {{0, "background"}, {1, "success"}}}},
//         MakeNameLabeler},
//   Code outside the library (a plug-in, a test) registers with one static line instead:
//        static LabelerRegistration reg{{"name", "what it labels", {...maps...}, MakeName}};
// bingrasp-inspect and bingrasp-annotate's tallies name each map's classes from here.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formats/labels.h"
#include "formats/scene.h"

namespace bingrasp {

struct GripperModel;
struct SceneGeometry;
class SweepIndex;
struct AnnotateOptions;
struct SurfaceMap;

// One map a labeler writes: labels/<name>, with its classes (empty: not a class map, e.g.
// the finger_angles bitmask).
struct LabelMapInfo {
  std::string name;
  std::vector<LabelClass> classes;
};

// What a labeler gets for one view.
struct LabelContext {
  const SceneGeometry* geometry = nullptr;
  const GripperModel* gripper = nullptr;
  const AnnotateOptions* options = nullptr;
  const SurfaceMap* surface = nullptr;
  int threads = 1;
  const SweepIndex* sweep_index = nullptr;  // the scene's, shared by its views (null: none)
};

class Labeler {
 public:
  virtual ~Labeler() = default;
  // Writes the labeler's maps into *view (replacing earlier ones).
  virtual void Label(const LabelContext& ctx, ViewRecord* view) const = 0;
  // True when Label() uses ctx.sweep_index (then the scene builds one for all its views).
  virtual bool uses_sweep_index() const { return false; }
};

using LabelerFactory = std::unique_ptr<Labeler> (*)();

struct LabelerInfo {
  std::string name;
  std::string description;
  std::vector<LabelMapInfo> maps;
  LabelerFactory make = nullptr;
};

// Built-in labelers (suction, finger, region) and any registered since, in that order.
std::vector<LabelerInfo> Labelers();
std::vector<std::string> LabelerNames();
// Adds a labeler; throws WorkError if its name or one of its maps' names is taken.
void RegisterLabeler(const LabelerInfo& info);
struct LabelerRegistration {
  explicit LabelerRegistration(const LabelerInfo& info) { RegisterLabeler(info); }
};
// The labeler `name`, or null when none has that name.
std::unique_ptr<Labeler> MakeLabeler(const std::string& name);
// The classes of labels/<map_name>, from the labeler that writes it; empty when no labeler
// writes such a map or it is not a class map.
std::vector<LabelClass> LabelMapClasses(const std::string& map_name);

// Pixel counts per class of every class map the views hold, named by their labelers.
class LabelTally {
 public:
  void Add(const ViewRecord& view);
  // One line per map: "finger: background 71.20%, success 9.10%, failure 19.70%".
  std::string Summary() const;

 private:
  std::map<std::string, std::vector<long long>> counts_;  // map -> count per value (256)
};

// ---- the built-in labelers (labeler.cpp lists them) ----
std::unique_ptr<Labeler> MakeSuctionLabeler();
std::unique_ptr<Labeler> MakeFingerLabeler();
std::unique_ptr<Labeler> MakeRegionLabeler();

}  // namespace bingrasp
