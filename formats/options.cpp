// The option table (see options.h).
#include "formats/options.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "formats/config.h"
#include "formats/error.h"

namespace bingrasp {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Shortest text of `v` for messages and help (locale-independent).
std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// Fails on the line of `key`, which may name a key of a nested section ("finger.length_m").
[[noreturn]] void FailAt(const ConfigMap& map, const std::string& key, const std::string& what) {
  const size_t dot = key.find('.');
  if (dot != std::string::npos) {
    const std::string head = key.substr(0, dot);
    if (map.Has(head)) FailAt(map.GetMap(head), key.substr(dot + 1), what);
  }
  map.Fail(key, what);
}

}  // namespace

std::string ExpectedOneOf(const std::vector<std::string>& choices, const std::string& got) {
  std::string list;
  for (size_t i = 0; i < choices.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
  }
  return "expected " + list + ", got '" + got + "'";
}

struct OptionField::Impl {
  std::string key, doc;
  bool integer = false;                        // numbers are whole (messages say "an integer")
  std::function<void(const ConfigMap&)> read;  // absent key: value kept
  std::function<void(ConfigWriter*)> write;
  std::function<std::vector<double>()> numbers;     // values to check, in the key's unit
  std::function<std::string()> text;                // text values (choices), or "" if none
  std::function<std::vector<std::string>()> texts;  // a list of names (choices each)
  std::function<std::string()> show;                // the value as help shows it
  bool is_range = false;                            // numbers() = {lo, hi}
  bool is_vector = false;
  bool has_limits = false;
  double lo = -HUGE_VAL, hi = HUGE_VAL;
  bool lo_open = false;
  std::vector<std::string> choices;
  size_t min_size = 0;
  bool run_level = false;
  bool obsolete = false;  // read and ignored; not in help

  std::string Limits() const {
    if (!has_limits) return "";
    if (lo_open) return std::isinf(hi) ? "> " + Num(lo) : "in (" + Num(lo) + ", " + Num(hi) + "]";
    return "in [" + Num(lo) + ", " + Num(hi) + "]";
  }
  // What is wrong with the current value, or "".
  std::string Problem() const {
    if (numbers) {
      const std::vector<double> v = numbers();
      if (is_vector && v.size() < min_size) {
        return "expected at least " + std::to_string(min_size) + " value" +
               (min_size == 1 ? "" : "s");
      }
      for (double x : v) {
        const bool finite = std::isfinite(x);
        const bool in = finite && (!has_limits || ((lo_open ? x > lo : x >= lo) && x <= hi));
        if (!in) {
          std::string what = integer ? "expected an integer" : "expected a finite number";
          if (has_limits)
            what = (integer ? "expected an integer " : "expected a value ") + Limits();
          return what + ", got " + Num(x);
        }
      }
      if (is_range && v.size() == 2 && v[0] > v[1]) {
        return "expected a range [lo, hi] with lo <= hi, got [" + Num(v[0]) + ", " + Num(v[1]) +
               "]";
      }
    }
    if (!choices.empty() && text) {
      const std::string t = text();
      if (std::find(choices.begin(), choices.end(), t) == choices.end()) {
        return ExpectedOneOf(choices, t);
      }
    }
    if (texts) {
      const std::vector<std::string> v = texts();
      if (v.size() < min_size) {
        return "expected at least " + std::to_string(min_size) + " name" +
               (min_size == 1 ? "" : "s");
      }
      for (size_t i = 0; i < v.size(); ++i) {
        if (!choices.empty() && std::find(choices.begin(), choices.end(), v[i]) == choices.end()) {
          return "element " + std::to_string(i) + ": " + ExpectedOneOf(choices, v[i]);
        }
        if (std::find(v.begin(), v.begin() + i, v[i]) != v.begin() + i) {
          return "'" + v[i] + "' is listed twice";
        }
      }
    }
    return "";
  }
};

OptionField::OptionField(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OptionField::~OptionField() = default;

OptionField& OptionField::Range(double lo, double hi) {
  impl_->has_limits = true;
  impl_->lo = lo;
  impl_->hi = hi;
  impl_->lo_open = false;
  return *this;
}

OptionField& OptionField::Above(double lo, double hi) {
  impl_->has_limits = true;
  impl_->lo = lo;
  impl_->hi = hi;
  impl_->lo_open = true;
  return *this;
}

OptionField& OptionField::Choices(std::vector<std::string> choices) {
  impl_->choices = std::move(choices);
  return *this;
}

OptionField& OptionField::MinSize(size_t n) {
  impl_->min_size = n;
  return *this;
}

OptionField& OptionField::RunLevel() {
  impl_->run_level = true;
  return *this;
}

struct OptionTable::Impl {
  struct Entry {
    std::unique_ptr<OptionField> field;  // or a section:
    std::string section_key, section_doc;
    std::unique_ptr<OptionTable> section;
    bool required = false;
  };
  struct RuleEntry {
    std::string key;
    std::function<bool()> ok;
    std::string what;
  };
  std::vector<Entry> entries;
  std::vector<RuleEntry> rules;
  std::vector<std::function<void(const ConfigMap&)>> after_read;
};

OptionTable::OptionTable() : impl_(std::make_unique<Impl>()) {}
OptionTable::~OptionTable() = default;

OptionField& OptionTable::AddField(std::unique_ptr<OptionField::Impl> impl) {
  Impl::Entry e;
  e.field = std::make_unique<OptionField>(std::move(impl));
  impl_->entries.push_back(std::move(e));
  return *impl_->entries.back().field;
}

namespace {

template <typename T>
std::unique_ptr<OptionField::Impl> Scalar(const std::string& key, T* value, const std::string& doc,
                                          bool integer) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->integer = integer;
  f->read = [key, value](const ConfigMap& m) { m.Read(key, value); };
  f->write = [key, value](ConfigWriter* w) { w->Set(key, *value); };
  f->numbers = [value]() { return std::vector<double>{static_cast<double>(*value)}; };
  return f;
}

}  // namespace

OptionField& OptionTable::Add(const std::string& key, double* value, const std::string& doc) {
  auto f = Scalar(key, value, doc, false);
  f->show = [value] { return Num(*value); };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, int* value, const std::string& doc) {
  auto f = Scalar(key, value, doc, true);
  f->show = [value] { return std::to_string(*value); };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, int64_t* value, const std::string& doc) {
  auto f = Scalar(key, value, doc, true);
  f->show = [value] { return std::to_string(*value); };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, uint64_t* value, const std::string& doc) {
  auto f = Scalar(key, value, doc, true);
  f->numbers = nullptr;  // every uint64 is valid; the reader refuses anything else
  f->show = [value] { return std::to_string(*value); };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, bool* value, const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->read = [key, value](const ConfigMap& m) { m.Read(key, value); };
  f->write = [key, value](ConfigWriter* w) { w->Set(key, *value); };
  f->show = [value] { return std::string(*value ? "true" : "false"); };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, std::string* value, const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->read = [key, value](const ConfigMap& m) { m.Read(key, value); };
  f->write = [key, value](ConfigWriter* w) { w->Set(key, *value); };
  f->text = [value] { return *value; };
  f->show = [value] { return value->empty() ? std::string("\"\"") : *value; };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, std::vector<double>* value,
                              const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->is_vector = true;
  f->read = [key, value](const ConfigMap& m) { m.Read(key, value); };
  f->write = [key, value](ConfigWriter* w) { w->Set(key, *value); };
  f->numbers = [value] { return *value; };
  f->show = [value] {
    std::string s = "[";
    for (size_t i = 0; i < value->size(); ++i) s += (i ? ", " : "") + Num((*value)[i]);
    return s + "]";
  };
  return AddField(std::move(f));
}

OptionField& OptionTable::Add(const std::string& key, std::vector<std::string>* value,
                              const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->read = [key, value](const ConfigMap& m) { m.Read(key, value); };
  f->write = [key, value](ConfigWriter* w) { w->Set(key, *value); };
  f->texts = [value] { return *value; };
  f->show = [value] {
    std::string s = "[";
    for (size_t i = 0; i < value->size(); ++i) s += (i ? ", " : "") + (*value)[i];
    return s + "]";
  };
  return AddField(std::move(f));
}

OptionField& OptionTable::AddRange(const std::string& key, double* lo, double* hi,
                                   const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->is_range = true;
  f->read = [key, lo, hi](const ConfigMap& m) { m.ReadRange(key, lo, hi); };
  f->write = [key, lo, hi](ConfigWriter* w) { w->SetRange(key, *lo, *hi); };
  f->numbers = [lo, hi] { return std::vector<double>{*lo, *hi}; };
  f->show = [lo, hi] { return "[" + Num(*lo) + ", " + Num(*hi) + "]"; };
  return AddField(std::move(f));
}

OptionField& OptionTable::AddRange(const std::string& key, int* lo, int* hi,
                                   const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->is_range = true;
  f->integer = true;
  f->read = [key, lo, hi](const ConfigMap& m) { m.ReadRange(key, lo, hi); };
  f->write = [key, lo, hi](ConfigWriter* w) { w->SetRange(key, *lo, *hi); };
  f->numbers = [lo, hi] { return std::vector<double>{double(*lo), double(*hi)}; };
  f->show = [lo, hi] { return "[" + std::to_string(*lo) + ", " + std::to_string(*hi) + "]"; };
  return AddField(std::move(f));
}

OptionField& OptionTable::AddDegrees(const std::string& key, double* radians,
                                     const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  f->read = [key, radians](const ConfigMap& m) {
    if (!m.Has(key)) return;  // the default stays exactly as declared
    double deg = 0;
    m.Read(key, &deg);
    *radians = deg * (kPi / 180.0);
  };
  f->write = [key, radians](ConfigWriter* w) { w->Set(key, *radians / (kPi / 180.0)); };
  f->numbers = [radians] { return std::vector<double>{*radians / (kPi / 180.0)}; };
  f->show = [radians] { return Num(*radians / (kPi / 180.0)); };
  return AddField(std::move(f));
}

OptionField& OptionTable::AddNamed(const std::string& key, std::function<std::string()> get,
                                   std::function<void(const std::string&)> set,
                                   const std::string& doc) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = doc;
  // The text read is kept, so that an unknown name is reported by the choices check.
  auto given = std::make_shared<std::string>();
  auto has_given = std::make_shared<bool>(false);
  f->read = [key, set, given, has_given](const ConfigMap& m) {
    if (!m.Has(key)) return;
    *given = m.GetString(key);
    *has_given = true;
    set(*given);
  };
  f->write = [key, get](ConfigWriter* w) { w->Set(key, get()); };
  f->text = [get, given, has_given] { return *has_given ? *given : get(); };
  f->show = get;
  return AddField(std::move(f));
}

void OptionTable::Obsolete(const std::string& key, const std::string& why) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = why;
  f->run_level = true;
  f->obsolete = true;
  f->read = [key](const ConfigMap& m) {
    double unused = 0.0;
    m.Read(key, &unused);
  };
  f->write = [](ConfigWriter*) {};
  f->show = [] { return std::string(); };
  AddField(std::move(f));
}

void OptionTable::Refuse(const std::string& key, const std::string& why) {
  auto f = std::make_unique<OptionField::Impl>();
  f->key = key;
  f->doc = why;
  f->run_level = true;
  f->obsolete = true;
  f->read = [key, why](const ConfigMap& m) {
    if (m.Has(key)) m.Fail(key, why);
  };
  f->write = [](ConfigWriter*) {};
  f->show = [] { return std::string(); };
  AddField(std::move(f));
}

OptionTable& OptionTable::Section(const std::string& key, const std::string& doc, bool required) {
  Impl::Entry e;
  e.section_key = key;
  e.section_doc = doc;
  e.section = std::make_unique<OptionTable>();
  e.required = required;
  impl_->entries.push_back(std::move(e));
  return *impl_->entries.back().section;
}

void OptionTable::Rule(const std::string& key, std::function<bool()> ok, const std::string& what) {
  impl_->rules.push_back({key, std::move(ok), what});
}

void OptionTable::AfterRead(std::function<void(const ConfigMap&)> hook) {
  impl_->after_read.push_back(std::move(hook));
}

void OptionTable::Read(const ConfigMap& map) const {
  for (const auto& e : impl_->entries) {
    if (e.field) {
      e.field->impl().read(map);
    } else if (map.Has(e.section_key)) {
      e.section->Read(map.GetMap(e.section_key));
    } else if (e.required) {
      map.Fail(e.section_key, "missing: the section (" + e.section_doc + ") is required here");
    }
  }
  map.Finish();  // a misspelt key is an error, not a silent default
  for (const auto& hook : impl_->after_read) hook(map);
  for (const auto& e : impl_->entries) {
    if (!e.field) continue;
    const std::string problem = e.field->impl().Problem();
    if (!problem.empty()) map.Fail(e.field->impl().key, problem);
  }
  for (const auto& r : impl_->rules) {
    if (!r.ok()) FailAt(map, r.key, r.what);
  }
}

void OptionTable::Write(ConfigWriter* w) const {
  for (const auto& e : impl_->entries) {
    if (e.field) {
      if (!e.field->impl().run_level) e.field->impl().write(w);
      continue;
    }
    w->BeginMap(e.section_key);
    e.section->Write(w);
    w->EndMap();
  }
}

void OptionTable::Check(const std::string& prefix) const {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  for (const auto& e : impl_->entries) {
    if (e.field) {
      const std::string problem = e.field->impl().Problem();
      if (!problem.empty()) throw InputError(p + e.field->impl().key + ": " + problem);
    } else {
      e.section->Check(p + e.section_key);
    }
  }
  for (const auto& r : impl_->rules) {
    if (!r.ok()) throw InputError(p + r.key + ": " + r.what);
  }
}

std::string OptionTable::Help(int indent) const {
  std::ostringstream out;
  const std::string pad(indent, ' ');
  for (const auto& e : impl_->entries) {
    if (!e.field) {
      out << pad << e.section_key << ":  # " << e.section_doc << (e.required ? " (required)" : "")
          << "\n"
          << e.section->Help(indent + 2);
      continue;
    }
    const OptionField::Impl& f = e.field->impl();
    if (f.obsolete) continue;
    out << pad << f.key << ": " << f.show() << "  # " << f.doc;
    std::string limits = f.Limits();
    if (!f.choices.empty()) {
      limits = "one of";
      for (const auto& c : f.choices) limits += " " + c;
    }
    if (!limits.empty()) out << " [" << limits << "]";
    if (f.run_level) out << " (not recorded in outputs)";
    out << "\n";
  }
  return out.str();
}

}  // namespace bingrasp
