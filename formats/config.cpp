#include "formats/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "formats/error.h"

namespace bingrasp {

namespace {

std::string Trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Locale-independent number parsing (yaml-cpp's conversions go through iostreams, which
// follow the global locale).
bool ParseDouble(const std::string& text, double* out) {
  std::string s = Trim(text);
  if (s.empty()) return false;
  if (s == ".inf" || s == "+.inf" || s == ".Inf" || s == ".INF") {
    *out = HUGE_VAL;
    return true;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    *out = -HUGE_VAL;
    return true;
  }
  if (s[0] == '+') s = s.substr(1);
  const char* end = s.data() + s.size();
  auto r = std::from_chars(s.data(), end, *out);
  return r.ec == std::errc() && r.ptr == end;
}

bool ParseInt(const std::string& text, int64_t* out) {
  std::string s = Trim(text);
  if (s.empty()) return false;
  if (s[0] == '+') s = s.substr(1);
  const char* end = s.data() + s.size();
  auto r = std::from_chars(s.data(), end, *out);
  return r.ec == std::errc() && r.ptr == end;
}

bool ParseBool(const std::string& text, bool* out) {
  const std::string s = Trim(text);
  if (s == "true" || s == "True" || s == "TRUE") {
    *out = true;
    return true;
  }
  if (s == "false" || s == "False" || s == "FALSE") {
    *out = false;
    return true;
  }
  return false;
}

// True if `s` is well-formed UTF-8 (no overlong forms, surrogates or code points > U+10FFFF).
bool IsUtf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int n = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    if (i + n >= s.size()) return false;  // truncated sequence
    for (int k = 1; k <= n; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    static const uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += n + 1;
  }
  return true;
}

const char* KindName(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "an undefined value";
  }
}

std::string Describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  return KindName(n);
}

}  // namespace

struct ConfigMap::Impl {
  std::string file;
  std::string path;  // key path of this map
  YAML::Node node;
  mutable std::set<std::string> used;     // keys read (or asked for)
  mutable std::set<std::string> queried;  // every key asked for, present or not
  mutable std::map<std::string, std::shared_ptr<Impl>> children;
  mutable std::map<std::string, std::vector<std::shared_ptr<Impl>>> child_lists;
  // Command-line overrides of the document: key path -> "--set a.b=v" (shared by all maps).
  std::shared_ptr<std::map<std::string, std::string>> overrides =
      std::make_shared<std::map<std::string, std::string>>();

  // The override that set `key_path` (or something below it), if any.
  const std::string* OverrideOf(const std::string& key_path) const {
    for (const auto& [k, text] : *overrides) {
      if (k == key_path || k.rfind(key_path + ".", 0) == 0) return &text;
    }
    return nullptr;
  }
  std::string Where(const std::string& key, int line) const {
    if (const std::string* o = OverrideOf(KeyPath(key))) return *o;
    return file + ":" + std::to_string(std::max(1, line));
  }

  std::string KeyPath(const std::string& key) const {
    return path.empty() ? key : path + "." + key;
  }
  int LineOf(const std::string& key) const {
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == key) return it->first.Mark().line + 1;
    }
    return node.Mark().line + 1;
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    std::ostringstream msg;
    msg << Where(key, LineOf(key)) << ": key '" << KeyPath(key) << "': " << what;
    throw InputError(msg.str());
  }
  // The value of `key`, marking it read; a null node if absent.
  YAML::Node Get(const std::string& key) const {
    queried.insert(key);
    YAML::Node v = node[key];  // const node: no insertion
    if (v.IsDefined()) used.insert(key);
    return v;
  }
  YAML::Node Require(const std::string& key) const {
    YAML::Node v = Get(key);
    if (!v.IsDefined()) Fail(key, "missing (required)");
    return v;
  }
  // YAML's own typing: a quoted scalar is text, even when it looks like a number.
  void RefuseQuoted(const std::string& key, const YAML::Node& v, const char* expected) const {
    if (v.IsScalar() && v.Tag() == "!") {
      Fail(key, std::string("expected ") + expected + ", got the quoted text \"" + v.Scalar() +
                    "\" (YAML reads quoted values as text: remove the quotes)");
    }
  }
  double ToDouble(const std::string& key, const YAML::Node& v) const {
    double d;
    RefuseQuoted(key, v, "a number");
    if (!v.IsScalar() || !ParseDouble(v.Scalar(), &d)) {
      Fail(key, "expected a number, got " + Describe(v));
    }
    return d;
  }
  int64_t ToInt(const std::string& key, const YAML::Node& v) const {
    int64_t i;
    RefuseQuoted(key, v, "an integer");
    if (!v.IsScalar() || !ParseInt(v.Scalar(), &i)) {
      Fail(key, "expected an integer, got " + Describe(v));
    }
    return i;
  }
  std::vector<double> ToDoubles(const std::string& key, const YAML::Node& v) const {
    if (!v.IsSequence())
      Fail(key, "expected a sequence of numbers like [1, 2], got " + Describe(v));
    std::vector<double> out;
    for (const auto& e : v) {
      double d;
      RefuseQuoted(key, e, "a number");
      if (!e.IsScalar() || !ParseDouble(e.Scalar(), &d)) {
        Fail(key, "expected a sequence of numbers, element " + std::to_string(out.size()) + " is " +
                      Describe(e));
      }
      out.push_back(d);
    }
    return out;
  }
  void CheckDuplicates() const {
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar()) {
        std::ostringstream msg;
        msg << file << ":" << it->first.Mark().line + 1 << ": in '"
            << (path.empty() ? "<root>" : path) << "': keys must be plain names";
        throw InputError(msg.str());
      }
      const std::string& k = it->first.Scalar();
      if (!seen.insert(k).second) {
        std::ostringstream msg;
        msg << file << ":" << it->first.Mark().line + 1 << ": key '" << KeyPath(k)
            << "': duplicate key";
        throw InputError(msg.str());
      }
    }
  }
  void CollectUnused(std::vector<std::string>* out) const {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string& k = it->first.Scalar();
      if (!used.count(k)) {
        std::ostringstream msg;
        msg << Where(k, it->first.Mark().line + 1) << ": unknown key '" << KeyPath(k) << "'";
        if (!queried.empty()) {
          msg << " (known keys here: ";
          bool first = true;
          for (const auto& q : queried) {
            msg << (first ? "" : ", ") << q;
            first = false;
          }
          msg << ")";
        }
        out->push_back(msg.str());
      }
    }
    for (const auto& [k, c] : children) c->CollectUnused(out);
    for (const auto& [k, list] : child_lists) {
      for (const auto& c : list) c->CollectUnused(out);
    }
  }
};

ConfigMap::ConfigMap(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigMap::ConfigMap(const ConfigMap&) = default;
ConfigMap& ConfigMap::operator=(const ConfigMap&) = default;
ConfigMap::~ConfigMap() = default;

ConfigMap ConfigMap::LoadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file (does it exist?)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return LoadString(buffer.str(), path);
}

ConfigMap ConfigMap::LoadString(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << name << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw InputError(msg.str());
  }
  auto impl = std::make_shared<Impl>();
  impl->file = name;
  if (root.IsNull() || !root.IsDefined()) {
    impl->node = YAML::Node(YAML::NodeType::Map);  // an empty file is an empty mapping
  } else if (!root.IsMap()) {
    std::ostringstream msg;
    msg << name << ":" << root.Mark().line + 1 << ": expected a YAML mapping (key: value lines) at "
        << "the top, got " << KindName(root);
    throw InputError(msg.str());
  } else {
    impl->node = root;
  }
  impl->CheckDuplicates();
  return ConfigMap(impl);
}

const std::string& ConfigMap::file() const { return impl_->file; }
std::string ConfigMap::path() const { return impl_->path; }
int ConfigMap::line() const { return std::max(1, impl_->node.Mark().line + 1); }

bool ConfigMap::Empty() const { return impl_->node.size() == 0; }

void ConfigMap::Override(const std::string& assignment, const std::string& origin) {
  const std::string where = origin.empty() ? "--set " + assignment : origin;
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError(where + ": expected KEY=VALUE, e.g. --set annotate.stride=2");
  }
  const std::string key_path = Trim(assignment.substr(0, eq));
  const std::string value_text = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key_path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw InputError(where + ": empty key name in '" + key_path + "'");
    parts.push_back(part);
  }
  if (parts.empty()) throw InputError(where + ": expected KEY=VALUE");
  YAML::Node value;
  try {
    value = YAML::Load(value_text);
  } catch (const YAML::Exception& e) {
    throw InputError(where + ": the value is not valid YAML: " + e.msg);
  }
  if (!value.IsDefined() || value.IsNull()) {
    throw InputError(where + ": no value after '=' (quote an empty text: " + key_path + "=\"\")");
  }
  YAML::Node node;
  node.reset(impl_->node);
  std::string prefix = impl_->path;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    prefix = prefix.empty() ? parts[i] : prefix + "." + parts[i];
    YAML::Node child = node[parts[i]];
    if (!child.IsDefined() || child.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child.reset(node[parts[i]]);
    } else if (!child.IsMap()) {
      throw InputError(where + ": '" + prefix + "' is not a section (key: value mapping)");
    }
    node.reset(child);
  }
  node[parts.back()] = value;
  (*impl_->overrides)[impl_->KeyPath(key_path)] = where;
}

bool ConfigMap::Has(const std::string& key) const {
  impl_->queried.insert(key);
  const YAML::Node& node = impl_->node;
  return node[key].IsDefined();
}

std::vector<std::string> ConfigMap::Keys() const {
  std::vector<std::string> keys;
  for (auto it = impl_->node.begin(); it != impl_->node.end(); ++it) {
    keys.push_back(it->first.Scalar());
  }
  return keys;
}

double ConfigMap::GetDouble(const std::string& key) const {
  return impl_->ToDouble(key, impl_->Require(key));
}

int64_t ConfigMap::GetInt(const std::string& key) const {
  return impl_->ToInt(key, impl_->Require(key));
}

bool ConfigMap::GetBool(const std::string& key) const {
  YAML::Node v = impl_->Require(key);
  bool b;
  impl_->RefuseQuoted(key, v, "true or false");
  if (!v.IsScalar() || !ParseBool(v.Scalar(), &b)) {
    impl_->Fail(key, "expected true or false, got " + Describe(v));
  }
  return b;
}

std::string ConfigMap::GetString(const std::string& key) const {
  YAML::Node v = impl_->Require(key);
  if (!v.IsScalar()) impl_->Fail(key, "expected a text value, got " + Describe(v));
  if (!IsUtf8(v.Scalar())) impl_->Fail(key, "the text is not valid UTF-8");
  return v.Scalar();
}

std::vector<double> ConfigMap::GetDoubles(const std::string& key) const {
  return impl_->ToDoubles(key, impl_->Require(key));
}

std::vector<std::string> ConfigMap::GetStrings(const std::string& key) const {
  YAML::Node v = impl_->Require(key);
  if (!v.IsSequence()) impl_->Fail(key, "expected a sequence of text values, got " + Describe(v));
  std::vector<std::string> out;
  for (const auto& e : v) {
    if (!e.IsScalar()) {
      impl_->Fail(key, "expected a sequence of text values, element " + std::to_string(out.size()) +
                           " is " + Describe(e));
    }
    if (!IsUtf8(e.Scalar())) {
      impl_->Fail(key, "element " + std::to_string(out.size()) + " is not valid UTF-8 text");
    }
    out.push_back(e.Scalar());
  }
  return out;
}

ConfigMap ConfigMap::GetMap(const std::string& key) const {
  auto found = impl_->children.find(key);
  if (found != impl_->children.end()) return ConfigMap(found->second);
  YAML::Node v = impl_->Require(key);
  if (!v.IsMap())
    impl_->Fail(key, "expected a mapping (nested key: value lines), got " + Describe(v));
  auto child = std::make_shared<Impl>();
  child->file = impl_->file;
  child->path = impl_->KeyPath(key);
  child->overrides = impl_->overrides;
  child->node.reset(v);
  child->CheckDuplicates();
  impl_->children[key] = child;
  return ConfigMap(child);
}

std::vector<ConfigMap> ConfigMap::GetMaps(const std::string& key) const {
  auto found = impl_->child_lists.find(key);
  std::vector<ConfigMap> out;
  if (found != impl_->child_lists.end()) {
    for (const auto& c : found->second) out.push_back(ConfigMap(c));
    return out;
  }
  YAML::Node v = impl_->Require(key);
  if (!v.IsSequence()) {
    impl_->Fail(key, "expected a sequence of mappings ('- key: value' items), got " + Describe(v));
  }
  std::vector<std::shared_ptr<Impl>> list;
  int i = 0;
  for (const auto& e : v) {
    if (!e.IsMap()) {
      std::ostringstream msg;
      msg << impl_->file << ":" << e.Mark().line + 1 << ": key '" << impl_->KeyPath(key) << "[" << i
          << "]': expected a mapping, got " << Describe(e);
      throw InputError(msg.str());
    }
    auto child = std::make_shared<Impl>();
    child->file = impl_->file;
    child->path = impl_->KeyPath(key) + "[" + std::to_string(i) + "]";
    child->overrides = impl_->overrides;
    child->node.reset(e);
    child->CheckDuplicates();
    list.push_back(child);
    out.push_back(ConfigMap(child));
    ++i;
  }
  impl_->child_lists[key] = list;
  return out;
}

void ConfigMap::Read(const std::string& key, double* value) const {
  YAML::Node v = impl_->Get(key);
  if (v.IsDefined()) *value = impl_->ToDouble(key, v);
}

void ConfigMap::Read(const std::string& key, int* value) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  int64_t i = impl_->ToInt(key, v);
  if (i < INT32_MIN || i > INT32_MAX) impl_->Fail(key, "integer out of range");
  *value = static_cast<int>(i);
}

void ConfigMap::Read(const std::string& key, int64_t* value) const {
  YAML::Node v = impl_->Get(key);
  if (v.IsDefined()) *value = impl_->ToInt(key, v);
}

void ConfigMap::Read(const std::string& key, uint64_t* value) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  impl_->RefuseQuoted(key, v, "an integer");
  std::string s = v.IsScalar() ? Trim(v.Scalar()) : "";
  if (!s.empty() && s[0] == '+') s = s.substr(1);
  uint64_t u;
  auto r = std::from_chars(s.data(), s.data() + s.size(), u);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    impl_->Fail(key, "expected an integer in [0, 18446744073709551615], got " + Describe(v));
  }
  *value = u;
}

void ConfigMap::Read(const std::string& key, bool* value) const {
  if (Has(key)) *value = GetBool(key);
}

void ConfigMap::Read(const std::string& key, std::string* value) const {
  if (Has(key)) *value = GetString(key);
}

void ConfigMap::Read(const std::string& key, std::vector<std::string>* value) const {
  if (Has(key)) *value = GetStrings(key);
}

void ConfigMap::Read(const std::string& key, std::vector<double>* value) const {
  YAML::Node v = impl_->Get(key);
  if (v.IsDefined()) *value = impl_->ToDoubles(key, v);
}

void ConfigMap::ReadRange(const std::string& key, double* lo, double* hi) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  if (v.IsScalar()) {
    *lo = *hi = impl_->ToDouble(key, v);
    return;
  }
  std::vector<double> d = impl_->ToDoubles(key, v);
  if (d.size() != 2) {
    impl_->Fail(key, "expected a range [lo, hi] of two numbers, got " + std::to_string(d.size()));
  }
  if (d[0] > d[1]) impl_->Fail(key, "expected a range [lo, hi] with lo <= hi");
  *lo = d[0];
  *hi = d[1];
}

void ConfigMap::ReadRange(const std::string& key, int* lo, int* hi) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  auto to_int = [&](const YAML::Node& e) {
    int64_t i = impl_->ToInt(key, e);
    if (i < INT32_MIN || i > INT32_MAX) impl_->Fail(key, "integer out of range");
    return static_cast<int>(i);
  };
  if (v.IsScalar()) {
    *lo = *hi = to_int(v);
    return;
  }
  if (!v.IsSequence() || v.size() != 2) {
    impl_->Fail(key, "expected a range [lo, hi] of two integers, got " + Describe(v));
  }
  int a = to_int(v[0]), b = to_int(v[1]);
  if (a > b) impl_->Fail(key, "expected a range [lo, hi] with lo <= hi");
  *lo = a;
  *hi = b;
}

void ConfigMap::Read(const std::string& key, Eigen::Vector3d* value) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  std::vector<double> d = impl_->ToDoubles(key, v);
  if (d.size() != 3)
    impl_->Fail(key, "expected 3 numbers [x, y, z], got " + std::to_string(d.size()));
  *value = Eigen::Vector3d(d[0], d[1], d[2]);
}

void ConfigMap::Read(const std::string& key, Eigen::Vector2d* value) const {
  YAML::Node v = impl_->Get(key);
  if (!v.IsDefined()) return;
  std::vector<double> d = impl_->ToDoubles(key, v);
  if (d.size() != 2) impl_->Fail(key, "expected 2 numbers [a, b], got " + std::to_string(d.size()));
  *value = Eigen::Vector2d(d[0], d[1]);
}

namespace {
std::string FormatDouble(double v);
}

void ConfigMap::CheckRange(const std::string& key, double value, double lo, double hi) const {
  if (!(value >= lo && value <= hi)) {
    impl_->Fail(key, "expected a value in [" + FormatDouble(lo) + ", " + FormatDouble(hi) +
                         "], got " + FormatDouble(value));
  }
}

void ConfigMap::CheckPositive(const std::string& key, double value) const {
  if (!(value > 0)) impl_->Fail(key, "expected a positive value, got " + FormatDouble(value));
}

void ConfigMap::Fail(const std::string& key, const std::string& what) const {
  impl_->Fail(key, what);
}

void ConfigMap::Finish() const {
  std::vector<std::string> unused;
  impl_->CollectUnused(&unused);
  if (unused.empty()) return;
  std::string msg = unused[0];
  for (size_t i = 1; i < unused.size(); ++i) msg += "\n  " + unused[i];
  throw InputError(msg);
}

// ---------------------------------------------------------------------------------------

namespace {

// Shortest text that parses back to exactly `v` (std::to_chars is locale-independent).
std::string FormatDouble(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

bool NeedsQuotes(const std::string& s) {
  if (s.empty()) return true;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == '/';
    if (!ok) return true;
  }
  if (s[0] == '-' || s[0] == '.') return true;
  // Plain scalars that YAML would read as something other than text.
  static const char* kSpecial[] = {"true", "false", "True", "False", "TRUE", "FALSE",
                                   "null", "Null",  "NULL", "yes",   "no",   "Yes",
                                   "No",   "on",    "off",  "y",     "n"};
  for (const char* w : kSpecial) {
    if (s == w) return true;
  }
  double d;
  if (ParseDouble(s, &d)) return true;
  return false;
}

std::string QuoteString(const std::string& s) {
  if (!NeedsQuotes(s)) return s;
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\x%02x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  return out + "\"";
}

}  // namespace

struct ConfigWriter::Impl {
  std::vector<std::string> lines;
  std::vector<size_t> open_maps;  // line index of each open BeginMap
  std::vector<bool> has_children;
  std::string Indent() const { return std::string(2 * open_maps.size(), ' '); }
  void Add(const std::string& key, const std::string& value) {
    lines.push_back(Indent() + QuoteString(key) + ": " + value);
    if (!has_children.empty()) has_children.back() = true;
  }
};

ConfigWriter::ConfigWriter() : impl_(std::make_unique<Impl>()) {}
ConfigWriter::~ConfigWriter() = default;

void ConfigWriter::BeginMap(const std::string& key) {
  if (!impl_->has_children.empty()) impl_->has_children.back() = true;
  impl_->lines.push_back(impl_->Indent() + QuoteString(key) + ":");
  impl_->open_maps.push_back(impl_->lines.size() - 1);
  impl_->has_children.push_back(false);
}

void ConfigWriter::EndMap() {
  if (impl_->open_maps.empty()) return;
  if (!impl_->has_children.back()) impl_->lines[impl_->open_maps.back()] += " {}";
  impl_->open_maps.pop_back();
  impl_->has_children.pop_back();
}

void ConfigWriter::Set(const std::string& key, double value) {
  impl_->Add(key, FormatDouble(value));
}

void ConfigWriter::Set(const std::string& key, int64_t value) {
  impl_->Add(key, std::to_string(value));  // integers format the same in every locale
}

void ConfigWriter::Set(const std::string& key, uint64_t value) {
  impl_->Add(key, std::to_string(value));
}

void ConfigWriter::Set(const std::string& key, bool value) {
  impl_->Add(key, value ? "true" : "false");
}

void ConfigWriter::Set(const std::string& key, const std::string& value) {
  impl_->Add(key, QuoteString(value));
}

void ConfigWriter::Set(const std::string& key, const std::vector<double>& value) {
  std::string s = "[";
  for (size_t i = 0; i < value.size(); ++i) s += (i ? ", " : "") + FormatDouble(value[i]);
  impl_->Add(key, s + "]");
}

void ConfigWriter::Set(const std::string& key, const std::vector<std::string>& value) {
  std::string s = "[";
  for (size_t i = 0; i < value.size(); ++i) s += (i ? ", " : "") + QuoteString(value[i]);
  impl_->Add(key, s + "]");
}

void ConfigWriter::SetRange(const std::string& key, double lo, double hi) {
  impl_->Add(key, "[" + FormatDouble(lo) + ", " + FormatDouble(hi) + "]");
}

void ConfigWriter::SetRange(const std::string& key, int lo, int hi) {
  impl_->Add(key, "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::string ConfigWriter::Text() const {
  std::vector<std::string> lines = impl_->lines;
  // Maps left open are closed as if EndMap had been called.
  std::vector<size_t> open = impl_->open_maps;
  std::vector<bool> kids = impl_->has_children;
  while (!open.empty()) {
    if (!kids.back()) lines[open.back()] += " {}";
    open.pop_back();
    kids.pop_back();
  }
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

}  // namespace bingrasp
