// The option table: strict reading, writing, checks and --set overrides (formats/options.h).
#include "formats/options.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/manifest.h"
#include "formats/test_util.h"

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

enum class Mode { kFast, kExact };

struct Inner {
  double length_m = 0.05;
  int count = 3;
  void Declare(OptionTable* t) {
    t->Add("length_m", &length_m, "a length").Range(0.01, 1.0);
    t->Add("count", &count, "a count").Range(1, 10);
  }
};

struct Toy {
  double width_m = 0.5;
  int64_t scenes = 10;
  uint64_t seed = 20240513;
  int lo = 5, hi = 25;
  double a = 0.1, b = 0.2;
  double yaw_rad = 5.0 * 3.14159265358979323846 / 180.0;
  bool flag = true;
  std::string name = "toy";
  std::vector<double> depths_m{0.005, 0.01};
  Mode mode = Mode::kFast;
  int jobs = 0;
  Inner inner;
  void Declare(OptionTable* t) {
    t->Add("width_m", &width_m, "a width").Above(0.0, 2.0);
    t->Add("scenes", &scenes, "scenes").Range(0, 1e9);
    t->Add("seed", &seed, "seed");
    t->AddRange("count", &lo, &hi, "an integer range").Range(0, 1000);
    t->AddRange("span", &a, &b, "a real range").Range(0.0, 1.0);
    t->AddDegrees("yaw_deg", &yaw_rad, "an angle").Range(0.0, 180.0);
    t->Add("flag", &flag, "a switch");
    t->Add("name", &name, "a name");
    t->Add("depths_m", &depths_m, "depths").Range(0.0, 0.1).MinSize(1);
    t->AddEnum("mode", &mode, {{"fast", Mode::kFast}, {"exact", Mode::kExact}}, "a mode");
    t->Add("jobs", &jobs, "threads").Range(0, 64).RunLevel();
    inner.Declare(&t->Section("inner", "a nested section"));
    t->Rule(
        "inner.length_m", [this] { return inner.length_m <= width_m; }, "must not exceed width_m");
  }
};

std::string Written(const Toy& t) {
  ConfigWriter w;
  WriteOptions(t, &w);
  return w.Text();
}

Toy Parse(const std::string& text) {
  return ReadOptions<Toy>(ConfigMap::LoadString(text, "t.yaml"));
}

TEST(OptionTable, DefaultsPassCheckAndRoundTripToIdenticalText) {
  const Toy d;
  EXPECT_NO_THROW(CheckOptions(d, "toy"));
  const std::string text = Written(d);
  EXPECT_EQ(Written(Parse(text)), text);
  // Integer ranges stay integers; run-level keys are not recorded; enums by name.
  EXPECT_NE(text.find("count: [5, 25]\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("jobs"), std::string::npos) << text;
  EXPECT_NE(text.find("mode: fast\n"), std::string::npos) << text;
  EXPECT_NE(text.find("inner:\n  length_m: 0.05\n  count: 3\n"), std::string::npos) << text;
}

TEST(OptionTable, ReadsEveryKindOfField) {
  const Toy t = Parse(
      "width_m: 1.5\nscenes: 3\nseed: 18446744073709551615\ncount: [2, 4]\nspan: 0.3\n"
      "yaw_deg: 90\nflag: false\nname: x\ndepths_m: [0.02]\nmode: exact\njobs: 2\n"
      "inner:\n  count: 7\n");
  EXPECT_EQ(t.width_m, 1.5);
  EXPECT_EQ(t.scenes, 3);
  EXPECT_EQ(t.seed, UINT64_MAX);
  EXPECT_EQ(t.lo, 2);
  EXPECT_EQ(t.hi, 4);
  EXPECT_EQ(t.a, 0.3);
  EXPECT_EQ(t.b, 0.3);
  EXPECT_NEAR(t.yaw_rad, 3.14159265358979323846 / 2, 1e-15);
  EXPECT_FALSE(t.flag);
  EXPECT_EQ(t.depths_m.size(), 1u);
  EXPECT_EQ(t.mode, Mode::kExact);
  EXPECT_EQ(t.jobs, 2);
  EXPECT_EQ(t.inner.count, 7);
  // The largest seed is written as itself, and read back (it was written as -1 before).
  EXPECT_NE(Written(t).find("seed: 18446744073709551615\n"), std::string::npos);
  EXPECT_EQ(Written(Parse(Written(t))), Written(t));
}

TEST(OptionTable, RangeErrorsNameTheKeysOwnLine) {
  // #16 item 10: a nested key's error is on its own line, not on the section's.
  std::string e = ErrorOf([] { Parse("name: x\ninner:\n  count: 3\n  length_m: 5\n"); });
  EXPECT_NE(e.find("t.yaml:4: key 'inner.length_m': expected a value in [0.01, 1], got 5"),
            std::string::npos)
      << e;
  // A rule between fields of two sections also names the nested key's line.
  e = ErrorOf([] { Parse("width_m: 0.02\ninner:\n  count: 3\n  length_m: 0.5\n"); });
  EXPECT_NE(e.find("t.yaml:4: key 'inner.length_m': must not exceed width_m"), std::string::npos)
      << e;
  e = ErrorOf([] { Parse("width_m: 0\n"); });
  EXPECT_NE(e.find("t.yaml:1: key 'width_m': expected a value in (0, 2], got 0"), std::string::npos)
      << e;
  e = ErrorOf([] { Parse("count: [1, 2000]\n"); });
  EXPECT_NE(e.find("key 'count': expected an integer in [0, 1000], got 2000"), std::string::npos)
      << e;
  e = ErrorOf([] { Parse("mode: slow\n"); });
  EXPECT_NE(e.find("key 'mode': expected fast or exact, got 'slow'"), std::string::npos) << e;
  e = ErrorOf([] { Parse("depths_m: []\n"); });
  EXPECT_NE(e.find("key 'depths_m': expected at least 1 value"), std::string::npos) << e;
  e = ErrorOf([] { Parse("width_m: .nan\n"); });
  EXPECT_NE(e.find("key 'width_m'"), std::string::npos) << e;
  e = ErrorOf([] { Parse("inner:\n  lenght_m: 0.1\n"); });
  EXPECT_NE(e.find("t.yaml:2: unknown key 'inner.lenght_m'"), std::string::npos) << e;
}

TEST(OptionTable, CheckNamesTheKeyOfStructsBuiltInCode) {
  Toy t;
  t.inner.count = 0;
  std::string e = ErrorOf([&] { CheckOptions(t, "toy"); });
  EXPECT_EQ(e, "toy.inner.count: expected an integer in [1, 10], got 0");
  t = Toy();
  t.lo = 9;
  t.hi = 3;
  e = ErrorOf([&] { CheckOptions(t, "toy"); });
  EXPECT_EQ(e, "toy.count: expected a range [lo, hi] with lo <= hi, got [9, 3]");
  t = Toy();
  t.inner.length_m = 0.9;
  t.width_m = 0.5;
  e = ErrorOf([&] { CheckOptions(t, "toy"); });
  EXPECT_EQ(e, "toy.inner.length_m: must not exceed width_m");
}

TEST(OptionTable, SeedsOutsideTheUnsigned64BitRangeAreRefused) {
  // #16 item 11: -1 and 2^64 and beyond no longer wrap to 18446744073709551615.
  for (const char* bad : {"-1", "99999999999999999999999", "18446744073709551616", "1.5"}) {
    const std::string e = ErrorOf([&] { Parse(std::string("seed: ") + bad + "\n"); });
    EXPECT_NE(e.find("key 'seed': expected an integer in [0, 18446744073709551615]"),
              std::string::npos)
        << bad << ": " << e;
  }
}

TEST(OptionTable, QuotedNumbersAreTextAndRefused) {
  // YAML's own typing: "8" is a string. Refused with a message that says so.
  std::string e = ErrorOf([] { Parse("scenes: \"8\"\n"); });
  EXPECT_NE(e.find("key 'scenes': expected an integer, got the quoted text \"8\""),
            std::string::npos)
      << e;
  e = ErrorOf([] { Parse("flag: 'true'\n"); });
  EXPECT_NE(e.find("key 'flag'"), std::string::npos) << e;
  e = ErrorOf([] { Parse("span: [0.1, '0.2']\n"); });
  EXPECT_NE(e.find("key 'span'"), std::string::npos) << e;
  // A quoted text stays fine for text keys.
  EXPECT_EQ(Parse("name: \"8\"\n").name, "8");
}

TEST(OptionTable, TextMustBeUtf8) {
  // A raw 0xff byte (a Latin-1 file, say): not UTF-8, so not text h5py or JSON can carry.
  const std::string e = ErrorOf([] { Parse("name: caf\xe9\n"); });
  EXPECT_NE(e.find("key 'name': the text is not valid UTF-8"), std::string::npos) << e;
  EXPECT_EQ(Parse("name: Ölkanne\n").name, "Ölkanne");
}

TEST(OptionTable, ManifestNamesMustBeUtf8) {
  // #16 item 11: such a name broke inspect --json and h5py's asstr() later on.
  testing_util::TempDir dir;
  testing_util::WriteText(dir.File("objects.yaml"),
                          "objects:\n  - name: caf\xe9\n    mesh: none.obj\n    mass_kg: 0.1\n");
  const std::string e = ErrorOf([&] { LoadManifest(dir.File("objects.yaml")); });
  EXPECT_NE(e.find("objects.yaml:2: key 'objects[0].name': the text is not valid UTF-8"),
            std::string::npos)
      << e;
}

TEST(OptionTable, RequiredSectionsAreNotSilentlyDefaulted) {
  struct Whole {
    Inner finger;
    void Declare(OptionTable* t) { finger.Declare(&t->Section("finger", "the fingers", true)); }
  };
  const std::string e =
      ErrorOf([] { ReadOptions<Whole>(ConfigMap::LoadString("\n# nothing\n", "g.yaml")); });
  EXPECT_NE(e.find("g.yaml:1: key 'finger': missing"), std::string::npos) << e;
}

TEST(ConfigOverride, SetsAKeyWithTheSameChecksAsTheFile) {
  ConfigMap c = ConfigMap::LoadString("width_m: 1.0\n", "t.yaml");
  c.Override("inner.count=9");
  c.Override("count=[1, 2]");
  c.Override("width_m=0.7");
  const Toy t = ReadOptions<Toy>(c);
  EXPECT_EQ(t.inner.count, 9);
  EXPECT_EQ(t.hi, 2);
  EXPECT_EQ(t.width_m, 0.7);

  auto error_with = [](const std::string& set) {
    return ErrorOf([&] {
      ConfigMap m = ConfigMap::LoadString("width_m: 1.0\n", "t.yaml");
      m.Override(set);
      ReadOptions<Toy>(m);
    });
  };
  std::string e = error_with("inner.count=99");
  EXPECT_NE(e.find("--set inner.count=99: key 'inner.count': expected an integer in [1, 10]"),
            std::string::npos)
      << e;
  e = error_with("inner.cuont=2");
  EXPECT_NE(e.find("--set inner.cuont=2: unknown key 'inner.cuont'"), std::string::npos) << e;
  e = error_with("seed=-1");
  EXPECT_NE(e.find("--set seed=-1: key 'seed'"), std::string::npos) << e;
  e = error_with("stride");
  EXPECT_NE(e.find("--set stride: expected KEY=VALUE"), std::string::npos) << e;
  e = error_with("width_m=");
  EXPECT_NE(e.find("no value"), std::string::npos) << e;
  e = error_with("width_m.x=1");
  EXPECT_NE(e.find("'width_m' is not a section"), std::string::npos) << e;
}

TEST(ConfigMap, EmptyFilesReportLineOne) {
  const ConfigMap c = ConfigMap::LoadString("# only a comment\n", "empty.yaml");
  EXPECT_TRUE(c.Empty());
  EXPECT_EQ(c.line(), 1);
  const std::string e = ErrorOf([&] { c.GetMaps("objects"); });
  EXPECT_NE(e.find("empty.yaml:1: key 'objects': missing"), std::string::npos) << e;
}

TEST(OptionTable, HelpListsEveryKeyWithItsDefaultAndLimits) {
  const std::string help = OptionsHelp<Toy>();
  EXPECT_NE(help.find("width_m: 0.5  # a width [in (0, 2]]"), std::string::npos) << help;
  EXPECT_NE(help.find("mode: fast  # a mode [one of fast exact]"), std::string::npos) << help;
  EXPECT_NE(help.find("inner:  # a nested section\n  length_m: 0.05"), std::string::npos) << help;
}

}  // namespace
}  // namespace bingrasp
