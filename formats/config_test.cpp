#include "formats/config.h"

#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <limits>
#include <locale>

#include "formats/error.h"

namespace bingrasp {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(ConfigMap, ReadsTypedValuesAndNestedMaps) {
  const ConfigMap c = ConfigMap::LoadString(
      "width: 640\nscale: 0.25\nname: cam\nflag: true\nlist: [1, 2.5, -3e-3]\n"
      "camera:\n  fov_deg: 60\n  size_m: [0.1, 0.2, 0.3]\nitems:\n  - a: 1\n  - a: 2\n",
      "cfg.yaml");
  EXPECT_EQ(c.GetInt("width"), 640);
  EXPECT_DOUBLE_EQ(c.GetDouble("scale"), 0.25);
  EXPECT_DOUBLE_EQ(c.GetDouble("width"), 640.0);  // an integer is a number too
  EXPECT_EQ(c.GetString("name"), "cam");
  EXPECT_TRUE(c.GetBool("flag"));
  EXPECT_EQ(c.GetDoubles("list"), (std::vector<double>{1, 2.5, -3e-3}));
  const ConfigMap cam = c.GetMap("camera");
  EXPECT_EQ(cam.path(), "camera");
  EXPECT_EQ(cam.line(), 7);
  double fov = 0;
  cam.Read("fov_deg", &fov);
  EXPECT_DOUBLE_EQ(fov, 60);
  Eigen::Vector3d size;
  cam.Read("size_m", &size);
  EXPECT_DOUBLE_EQ(size.z(), 0.3);
  const auto items = c.GetMaps("items");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[1].GetInt("a"), 2);
  EXPECT_EQ(c.Keys(), (std::vector<std::string>{"width", "scale", "name", "flag", "list", "camera",
                                                "items"}));
  items[0].GetInt("a");
  c.Finish();  // everything read
}

TEST(ConfigMap, OptionalValuesKeepDefaults) {
  const ConfigMap c = ConfigMap::LoadString("a: 2\n", "cfg.yaml");
  double a = 1, b = 7;
  int n = 3;
  std::string s = "keep";
  c.Read("a", &a);
  c.Read("b", &b);
  c.Read("n", &n);
  c.Read("s", &s);
  EXPECT_EQ(a, 2);
  EXPECT_EQ(b, 7);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(s, "keep");
  c.Finish();
}

TEST(ConfigMap, UnknownKeyNamesFileLineAndKey) {
  const ConfigMap c =
      ConfigMap::LoadString("camera:\n  fov_deg: 60\n  fov_dg: 61\nseed: 1\n", "gen.yaml");
  const ConfigMap cam = c.GetMap("camera");
  double fov = 0;
  cam.Read("fov_deg", &fov);
  int64_t seed = 0;
  c.Read("seed", &seed);
  const std::string e = ErrorOf([&] { c.Finish(); });
  EXPECT_NE(e.find("gen.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("'camera.fov_dg'"), std::string::npos) << e;
  EXPECT_NE(e.find("fov_deg"), std::string::npos) << e;  // what it could have meant
}

TEST(ConfigMap, WrongTypesAndMissingKeys) {
  const ConfigMap c = ConfigMap::LoadString(
      "size:\n  width: abc\n  ratio: 1,5\n  list: [1, x]\n  flag: maybe\n  pair: [3, 1]\n",
      "cfg.yaml");
  const ConfigMap s = c.GetMap("size");
  std::string e = ErrorOf([&] { s.GetInt("width"); });
  EXPECT_NE(e.find("cfg.yaml:2: key 'size.width': expected an integer"), std::string::npos) << e;
  e = ErrorOf([&] { s.GetDouble("ratio"); });  // a decimal comma is not a number
  EXPECT_NE(e.find("cfg.yaml:3: key 'size.ratio': expected a number"), std::string::npos) << e;
  e = ErrorOf([&] { s.GetDoubles("list"); });
  EXPECT_NE(e.find("key 'size.list'"), std::string::npos) << e;
  e = ErrorOf([&] { s.GetBool("flag"); });
  EXPECT_NE(e.find("expected true or false"), std::string::npos) << e;
  e = ErrorOf([&] { s.GetDouble("height"); });
  EXPECT_NE(e.find("key 'size.height': missing"), std::string::npos) << e;
  double lo = 0, hi = 0;
  e = ErrorOf([&] { s.ReadRange("pair", &lo, &hi); });
  EXPECT_NE(e.find("lo <= hi"), std::string::npos) << e;
  e = ErrorOf([&] { s.CheckRange("width", 7.0, 0.0, 5.0); });
  EXPECT_NE(e.find("[0.0, 5.0]"), std::string::npos) << e;
}

TEST(ConfigMap, RangesAcceptScalarOrPair) {
  const ConfigMap c = ConfigMap::LoadString("a: [0.5, 2]\nb: 3\nn: [2, 9]\n", "cfg.yaml");
  double lo = 0, hi = 0;
  c.ReadRange("a", &lo, &hi);
  EXPECT_EQ(lo, 0.5);
  EXPECT_EQ(hi, 2);
  c.ReadRange("b", &lo, &hi);
  EXPECT_EQ(lo, 3);
  EXPECT_EQ(hi, 3);
  int ilo = 0, ihi = 0;
  c.ReadRange("n", &ilo, &ihi);
  EXPECT_EQ(ilo, 2);
  EXPECT_EQ(ihi, 9);
}

TEST(ConfigMap, SyntaxErrorsAndDuplicatesAndBadRoots) {
  std::string e = ErrorOf([] { ConfigMap::LoadString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("syntax"), std::string::npos) << e;
  e = ErrorOf([] { ConfigMap::LoadString("a: 1\na: 2\n", "dup.yaml"); });
  EXPECT_NE(e.find("dup.yaml:2: key 'a': duplicate"), std::string::npos) << e;
  e = ErrorOf([] { ConfigMap::LoadString("- 1\n- 2\n", "list.yaml"); });
  EXPECT_NE(e.find("expected a YAML mapping"), std::string::npos) << e;
  e = ErrorOf([] { ConfigMap::LoadFile("/nonexistent/dir/x.yaml"); });
  EXPECT_NE(e.find("/nonexistent/dir/x.yaml"), std::string::npos) << e;
  EXPECT_NO_THROW(ConfigMap::LoadString("", "empty.yaml").Finish());
}

// A comma-decimal locale, as de_DE uses, built without needing installed locales.
struct CommaDecimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

std::string WriteAndCheckRoundTrip(const std::vector<double>& values) {
  ConfigWriter w;
  w.BeginMap("numbers");
  for (size_t i = 0; i < values.size(); ++i) w.Set("v" + std::to_string(i), values[i]);
  w.EndMap();
  w.Set("list", values);
  const std::string text = w.Text();
  const ConfigMap c = ConfigMap::LoadString(text, "written.yaml");
  const ConfigMap n = c.GetMap("numbers");
  for (size_t i = 0; i < values.size(); ++i) {
    const double back = n.GetDouble("v" + std::to_string(i));
    EXPECT_EQ(std::memcmp(&back, &values[i], sizeof(double)), 0)
        << "value " << values[i] << " came back as " << back << " from:\n"
        << text;
  }
  EXPECT_EQ(c.GetDoubles("list"), values);
  c.Finish();
  return text;
}

const std::vector<double> kTrickyDoubles = {
    0.1,         1.0 / 3.0,     2.0 / 3.0,
    1e-300,      6.02214076e23, -2.5,
    1234567.125, 5e-324,        std::numeric_limits<double>::max(),
    0.3048,      1e22,          100.0,
    0.0};

TEST(ConfigWriter, DoublesRoundTripExactly) { WriteAndCheckRoundTrip(kTrickyDoubles); }

TEST(ConfigWriter, LocaleIndependent) {
  const std::string reference = WriteAndCheckRoundTrip(kTrickyDoubles);
  // The C locale (printf, strtod) where a German one is installed ...
  const char* old_c = std::setlocale(LC_ALL, nullptr);
  const std::string saved_c = old_c ? old_c : "C";
  bool c_locale_changed = false;
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "de_DE"}) {
    if (std::setlocale(LC_ALL, name)) {
      c_locale_changed = true;
      break;
    }
  }
  // ... and always the C++ global locale (iostreams), with a decimal comma.
  const std::locale saved =
      std::locale::global(std::locale(std::locale::classic(), new CommaDecimal));
  std::ostringstream probe;
  probe << 1.5;
  EXPECT_EQ(probe.str(), "1,5");  // the test really runs under a comma locale
  const std::string text = WriteAndCheckRoundTrip(kTrickyDoubles);
  EXPECT_EQ(text, reference);
  const ConfigMap c = ConfigMap::LoadString("x: 0.125\ny: 1e-3\n", "cfg.yaml");
  EXPECT_EQ(c.GetDouble("x"), 0.125);
  EXPECT_EQ(c.GetDouble("y"), 1e-3);
  std::locale::global(saved);
  if (c_locale_changed) std::setlocale(LC_ALL, saved_c.c_str());
  if (!c_locale_changed) {
    std::cout << "note: no de_DE C locale installed; tested with a comma-decimal C++ locale\n";
  }
}

TEST(ConfigWriter, StringsIntsBoolsAndNesting) {
  const std::vector<std::string> strings = {
      "plain",      "",         "true",     "123",
      "1e5",        "a: b",     "quote\"d", "back\\slash",
      "two\nlines", "- dash",   "#hash",    "samples/objects.yaml",
      "null",       "tab\there"};
  ConfigWriter w;
  w.BeginMap("outer");
  w.BeginMap("inner");
  w.Set("n", static_cast<int64_t>(-42));
  w.Set("big", static_cast<int64_t>(9007199254740993LL));
  w.Set("yes", true);
  w.EndMap();
  w.BeginMap("empty");
  w.EndMap();
  for (size_t i = 0; i < strings.size(); ++i) w.Set("s" + std::to_string(i), strings[i]);
  w.SetRange("range", 0.25, 4.0);
  w.EndMap();
  const std::string text = w.Text();
  const ConfigMap c = ConfigMap::LoadString(text, "w.yaml");
  const ConfigMap outer = c.GetMap("outer");
  const ConfigMap inner = outer.GetMap("inner");
  EXPECT_EQ(inner.GetInt("n"), -42);
  EXPECT_EQ(inner.GetInt("big"), 9007199254740993LL);
  EXPECT_TRUE(inner.GetBool("yes"));
  EXPECT_TRUE(outer.GetMap("empty").Keys().empty());
  for (size_t i = 0; i < strings.size(); ++i) {
    EXPECT_EQ(outer.GetString("s" + std::to_string(i)), strings[i]) << text;
  }
  double lo, hi;
  outer.ReadRange("range", &lo, &hi);
  EXPECT_EQ(lo, 0.25);
  EXPECT_EQ(hi, 4);
  c.Finish();
}

}  // namespace
}  // namespace bingrasp
