// One declaration per option. Every options struct declares its fields once, in a
// `void Declare(OptionTable* t)` member (COLMAP's AddDefaultOption, Drake's Serialize):
//
//   void CameraOptions::Declare(OptionTable* t) {
//     t->Add("views", &views, "views per scene").Range(1, 1000);
//     t->AddRange("distance_m", &distance_min_m, &distance_max_m, "camera to look-at point")
//         .Range(0.05, 10.0);
//     t->Rule("tilt_max_deg", [this] { return tilt_max_deg < 90; }, "must be below 90");
//   }
//
// and everything else is derived from that table: strict reading of a config section
// (ReadOptions: "file:line: key 'camera.views': ..." on the key's own line, unknown keys
// refused), the resolved config (WriteOptions), validation of structs built in code
// (CheckOptions: "camera.views: ..."), and the documentation (OptionsHelp). Overrides from
// the command line (`--set camera.views=2`) are applied to the YAML tree before reading
// (ConfigMap::Override), so they take exactly the same checks as a file.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace bingrasp {

class ConfigMap;
class ConfigWriter;

// One declared option. The builder methods return *this so limits chain after Add.
class OptionField {
 public:
  // Numbers (every element of a range or vector) must lie in [lo, hi].
  OptionField& Range(double lo, double hi);
  // Numbers must be > lo (and <= hi).
  OptionField& Above(double lo, double hi = HUGE_VAL);
  // The text (every element of a list) must be one of `choices`.
  OptionField& Choices(std::vector<std::string> choices);
  // A vector needs at least this many elements.
  OptionField& MinSize(size_t n);
  // Written to no output: a run-level setting (e.g. worker threads) that must not change
  // the bytes of what a run makes.
  OptionField& RunLevel();

  struct Impl;
  explicit OptionField(std::unique_ptr<Impl> impl);
  ~OptionField();
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

class OptionTable {
 public:
  OptionTable();
  ~OptionTable();
  OptionTable(const OptionTable&) = delete;
  OptionTable& operator=(const OptionTable&) = delete;

  OptionField& Add(const std::string& key, double* value, const std::string& doc);
  OptionField& Add(const std::string& key, int* value, const std::string& doc);
  OptionField& Add(const std::string& key, int64_t* value, const std::string& doc);
  OptionField& Add(const std::string& key, uint64_t* value, const std::string& doc);
  OptionField& Add(const std::string& key, bool* value, const std::string& doc);
  OptionField& Add(const std::string& key, std::string* value, const std::string& doc);
  OptionField& Add(const std::string& key, std::vector<double>* value, const std::string& doc);
  // A list of names (e.g. `labelers: [suction, finger]`); each appears at most once.
  OptionField& Add(const std::string& key, std::vector<std::string>* value, const std::string& doc);
  // A [lo, hi] range: a two-element sequence with lo <= hi, or one number meaning [v, v].
  OptionField& AddRange(const std::string& key, double* lo, double* hi, const std::string& doc);
  OptionField& AddRange(const std::string& key, int* lo, int* hi, const std::string& doc);
  // A value held in radians in code and written in degrees (the key ends in _deg).
  OptionField& AddDegrees(const std::string& key, double* radians, const std::string& doc);
  // A named choice stored as an enum (or bool): written and read by name.
  template <typename E>
  OptionField& AddEnum(const std::string& key, E* value,
                       std::vector<std::pair<std::string, E>> names, const std::string& doc) {
    std::vector<std::string> choices;
    for (const auto& n : names) choices.push_back(n.first);
    auto get = [value, names]() {
      for (const auto& n : names) {
        if (n.second == *value) return n.first;
      }
      return std::string("?");
    };
    auto set = [value, names](const std::string& s) {
      for (const auto& n : names) {
        if (n.first == s) *value = n.second;
      }
    };
    return AddNamed(key, get, set, doc).Choices(choices);
  }

  // A key that old files may carry: accepted (any number) and ignored, never written.
  void Obsolete(const std::string& key, const std::string& why);
  // A key (or section) that must not be given here: present, it fails with "key: why" on
  // its line (a replaced key names its successor; another profile's block says why).
  void Refuse(const std::string& key, const std::string& why);
  // A nested mapping `key:` with its own table. Absent in a file: it keeps its defaults,
  // unless `required`.
  OptionTable& Section(const std::string& key, const std::string& doc, bool required = false);
  // A rule between fields, checked after every field is in range: `ok()` false fails with
  // "key: what" (the key's own line when read from a file).
  void Rule(const std::string& key, std::function<bool()> ok, const std::string& what);
  // Called after reading a file, before the checks, with the map that was read (for
  // defaults that follow other values when not given, e.g. the principal point).
  void AfterRead(std::function<void(const ConfigMap&)> hook);

  // Strict reading of `map`: every present key is read and checked; unknown keys, bad
  // types and out-of-range values throw InputError naming file, line and key.
  void Read(const ConfigMap& map) const;
  void Write(ConfigWriter* writer) const;
  // Throws InputError "prefix.key: what" for the first field out of its limits or rule.
  void Check(const std::string& prefix) const;
  // One line per option: "key: default  doc [limits]", sections indented.
  std::string Help(int indent = 0) const;

 private:
  OptionField& AddNamed(const std::string& key, std::function<std::string()> get,
                        std::function<void(const std::string&)> set, const std::string& doc);
  OptionField& AddField(std::unique_ptr<OptionField::Impl> impl);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Reads `map` into a copy of `defaults` through T::Declare.
template <typename T>
T ReadOptions(const ConfigMap& map, T defaults = T()) {
  OptionTable table;
  defaults.Declare(&table);
  table.Read(map);
  return defaults;
}

template <typename T>
void WriteOptions(const T& options, ConfigWriter* writer) {
  T copy = options;  // the table takes pointers
  OptionTable table;
  copy.Declare(&table);
  table.Write(writer);
}

// `prefix` names the section in messages, e.g. "camera".
template <typename T>
void CheckOptions(const T& options, const std::string& prefix) {
  T copy = options;
  OptionTable table;
  copy.Declare(&table);
  table.Check(prefix);
}

// "expected a, b or c, got 'x'": the message of a name outside its choices.
std::string ExpectedOneOf(const std::vector<std::string>& choices, const std::string& got);

template <typename T>
std::string OptionsHelp(int indent = 0) {
  T defaults;
  OptionTable table;
  defaults.Declare(&table);
  return table.Help(indent);
}

}  // namespace bingrasp
