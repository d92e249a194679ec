// Strict YAML reading for configs, manifests and gripper files. Every key read is recorded;
// Finish() names each key nobody read, so a typo is an error, not a silent default
// (pbrt-v4's ReportUnused). Every error names the file, the line and the key path.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace bingrasp {

// A mapping node of a YAML document, with its file and key path for messages.
class ConfigMap {
 public:
  // Parses a YAML file whose root must be a mapping. Throws InputError if missing/malformed.
  static ConfigMap LoadFile(const std::string& path);
  // Parses YAML text (for tests and for configs embedded in scene files).
  static ConfigMap LoadString(const std::string& text, const std::string& name);
  ConfigMap(const ConfigMap&);
  ConfigMap& operator=(const ConfigMap&);
  ~ConfigMap();

  const std::string& file() const;  // path or name given to Load*
  std::string path() const;         // key path of this map, e.g. "camera.intrinsics"
  int line() const;                 // 1-based line of this map in the file

  bool Has(const std::string& key) const;
  std::vector<std::string> Keys() const;  // in file order

  // Required values: throw InputError if absent or of the wrong type.
  double GetDouble(const std::string& key) const;
  int64_t GetInt(const std::string& key) const;
  bool GetBool(const std::string& key) const;
  std::string GetString(const std::string& key) const;
  std::vector<double> GetDoubles(const std::string& key) const;  // a YAML sequence
  std::vector<std::string> GetStrings(const std::string& key) const;
  ConfigMap GetMap(const std::string& key) const;
  std::vector<ConfigMap> GetMaps(const std::string& key) const;  // a sequence of mappings

  // Optional values: `*value` keeps its default when the key is absent.
  void Read(const std::string& key, double* value) const;
  void Read(const std::string& key, int* value) const;
  void Read(const std::string& key, int64_t* value) const;
  void Read(const std::string& key, uint64_t* value) const;
  void Read(const std::string& key, bool* value) const;
  void Read(const std::string& key, std::string* value) const;
  void Read(const std::string& key, std::vector<double>* value) const;
  void Read(const std::string& key, std::vector<std::string>* value) const;
  // A [lo, hi] pair: a two-element sequence with lo <= hi, or a scalar meaning [v, v].
  void ReadRange(const std::string& key, double* lo, double* hi) const;
  void ReadRange(const std::string& key, int* lo, int* hi) const;
  // A fixed-size vector: a sequence of exactly N numbers.
  void Read(const std::string& key, Eigen::Vector3d* value) const;
  void Read(const std::string& key, Eigen::Vector2d* value) const;

  // Range checks for values already read: throw InputError naming the key and the range.
  void CheckRange(const std::string& key, double value, double lo, double hi) const;
  void CheckPositive(const std::string& key, double value) const;

  // An InputError for this map's key, with file and line: "file:line: key 'a.b': what".
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

  // Applies a command-line override "a.b.c=VALUE" (VALUE is YAML: 2, [1, 3], text) to this
  // document, creating missing maps. Messages about an overridden key name the override
  // instead of a file line; an unknown key stays an error when the options are read.
  // `origin` names the override in messages (default "--set ASSIGNMENT").
  void Override(const std::string& assignment, const std::string& origin = "");
  // True for a document without a single key (an empty or comment-only file).
  bool Empty() const;

  // Throws InputError listing every key of this map (and, recursively, of the maps fetched
  // through GetMap/GetMaps) that was never read.
  void Finish() const;

 private:
  struct Impl;
  explicit ConfigMap(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

// The YAML text of a resolved config, for writing into outputs. A tool builds it by
// emitting every option it used (its defaults included), so outputs carry what made them.
class ConfigWriter {
 public:
  ConfigWriter();
  ~ConfigWriter();
  void BeginMap(const std::string& key);  // nested mapping; EndMap closes it
  void EndMap();
  void Set(const std::string& key, double value);
  void Set(const std::string& key, int64_t value);
  void Set(const std::string& key, int value) { Set(key, static_cast<int64_t>(value)); }
  void Set(const std::string& key, uint64_t value);
  void Set(const std::string& key, bool value);
  void Set(const std::string& key, const std::string& value);
  void Set(const std::string& key, const char* value) { Set(key, std::string(value)); }
  void Set(const std::string& key, const std::vector<double>& value);
  void Set(const std::string& key, const std::vector<std::string>& value);
  void SetRange(const std::string& key, double lo, double hi);
  void SetRange(const std::string& key, int lo, int hi);  // integers stay integers
  std::string Text() const;  // locale-independent, round-trips doubles exactly

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bingrasp
