#include "formats/scene_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <thread>

#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/random.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

using testing_util::ReadBytes;
using testing_util::TempDir;
using testing_util::WriteText;

template <typename T>
Raster<T> RandomRaster(RandomStream* r, int w, int h, int c, double lo, double hi) {
  Raster<T> out(w, h, c);
  for (auto& v : out.data) v = static_cast<T>(r->Uniform(lo, hi));
  return out;
}

SceneRecord MakeRecord(uint64_t seed) {
  RandomStream r(seed, 0, "scene record");
  SceneRecord s;
  s.generator_version = "0.1.0-test";
  s.git_sha = "abc123";
  s.seed = seed;
  s.scene_index = 42;
  s.config_yaml = "dataset:\n  seed: 7\n  name: \"a b\"\n";
  s.manifest_path = "samples/objects.yaml";
  for (int i = 0; i < 3; ++i) {
    SceneObject o;
    o.name = "object_" + std::to_string(i);
    o.mesh_path = "meshes/o" + std::to_string(i) + ".obj";
    o.mesh_sha256 = std::string(64, 'a' + i);
    o.material = static_cast<MaterialClass>(i % 3);
    o.mass_kg = r.Uniform(0.01, 1);
    o.scale = r.Uniform(0.9, 1.1);
    // A rigid pose (the reader refuses others): a random rotation and translation.
    const Eigen::Vector4d q = Eigen::Vector4d(r.Normal(), r.Normal(), r.Normal(), r.Normal());
    o.world_from_object.topLeftCorner<3, 3>() =
        Eigen::Quaterniond(q.normalized()).toRotationMatrix();
    for (int k = 0; k < 3; ++k) o.world_from_object(k, 3) = r.Normal();
    s.objects.push_back(o);
  }
  s.bin.inner_size_m = {0.41, 0.31, 0.25};
  s.bin.wall_thickness_m = 0.012;
  s.bin.world_from_bin(0, 3) = 0.015;
  s.physics = {true, 3.25, 0.0007, 2, 19};
  const int w = 40, h = 30;
  for (int v = 0; v < 2; ++v) {
    ViewRecord view;
    view.intrinsics.width = w;
    view.intrinsics.height = h;
    view.intrinsics.K << 50, 0, 19.5, 0, 51, 14.5, 0, 0, 1;
    view.intrinsics.distortion = {0.1, -0.01, 0.001, 0.002, 0.0001};
    view.world_from_cam(2, 3) = 0.8 + v;
    view.rgb = RandomRaster<uint8_t>(&r, w, h, 3, 0, 256);
    view.depth_gt = RandomRaster<float>(&r, w, h, 1, 0.5, 1.2);
    view.depth = RandomRaster<float>(&r, w, h, 1, 0.0, 1.2);
    view.instance = RandomRaster<uint16_t>(&r, w, h, 1, 0, 4);
    view.normals = RandomRaster<float>(&r, w, h, 3, -1, 1);
    view.material = RandomRaster<uint8_t>(&r, w, h, 1, 0, 3);
    view.labels_u8["suction"] = RandomRaster<uint8_t>(&r, w, h, 1, 0, 3);
    view.labels_u8["finger"] = RandomRaster<uint8_t>(&r, w, h, 1, 0, 3);
    view.labels_u8["region"] = RandomRaster<uint8_t>(&r, w, h, 1, 0, 3);
    view.labels_u16["finger_angles"] = RandomRaster<uint16_t>(&r, w, h, 1, 0, 4096);
    view.scores["seal"] = RandomRaster<float>(&r, w, h, 1, 0, 1);
    view.scores["wrench"] = RandomRaster<float>(&r, w, h, 1, -100, 100);
    s.views.push_back(view);
  }
  return s;
}

template <typename T>
void ExpectRasterEq(const Raster<T>& a, const Raster<T>& b, const std::string& what) {
  EXPECT_EQ(a.width, b.width) << what;
  EXPECT_EQ(a.height, b.height) << what;
  EXPECT_EQ(a.channels, b.channels) << what;
  ASSERT_EQ(a.data.size(), b.data.size()) << what;
  EXPECT_TRUE(a.data == b.data) << what;
}

// float16 storage: each value comes back as its nearest half, within half precision.
void ExpectHalfEq(const Raster<float>& written, const Raster<float>& read,
                  const std::string& what) {
  ASSERT_EQ(written.data.size(), read.data.size()) << what;
  EXPECT_EQ(written.channels, read.channels) << what;
  for (size_t i = 0; i < written.data.size(); ++i) {
    const float x = written.data[i];
    ASSERT_EQ(read.data[i], HalfToFloat(FloatToHalf(x))) << what << " at " << i;
    ASSERT_LE(std::abs(read.data[i] - x), std::ldexp(std::abs(x), -11) + 1e-7f) << what;
  }
}

void ExpectScenesEqual(const SceneRecord& a, const SceneRecord& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.generator_version, b.generator_version);
  EXPECT_EQ(a.git_sha, b.git_sha);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.scene_index, b.scene_index);
  EXPECT_EQ(a.config_yaml, b.config_yaml);
  EXPECT_EQ(a.manifest_path, b.manifest_path);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].name, b.objects[i].name);
    EXPECT_EQ(a.objects[i].mesh_path, b.objects[i].mesh_path);
    EXPECT_EQ(a.objects[i].mesh_sha256, b.objects[i].mesh_sha256);
    EXPECT_EQ(a.objects[i].material, b.objects[i].material);
    EXPECT_EQ(a.objects[i].mass_kg, b.objects[i].mass_kg);
    EXPECT_EQ(a.objects[i].scale, b.objects[i].scale);
    EXPECT_EQ(a.objects[i].world_from_object, b.objects[i].world_from_object);
  }
  EXPECT_EQ(a.bin.inner_size_m, b.bin.inner_size_m);
  EXPECT_EQ(a.bin.wall_thickness_m, b.bin.wall_thickness_m);
  EXPECT_EQ(a.bin.world_from_bin, b.bin.world_from_bin);
  EXPECT_EQ(a.physics.settled, b.physics.settled);
  EXPECT_EQ(a.physics.simulated_time_s, b.physics.simulated_time_s);
  EXPECT_EQ(a.physics.max_penetration_m, b.physics.max_penetration_m);
  EXPECT_EQ(a.physics.removed_objects, b.physics.removed_objects);
  EXPECT_EQ(a.physics.spawned_objects, b.physics.spawned_objects);
}

TEST(SceneIo, RoundTripIsExact) {
  TempDir dir;
  const SceneRecord s = MakeRecord(1);
  const std::string path = dir.File("scene.h5");
  WriteScene(path, s);
  const SceneRecord r = ReadScene(path);
  ExpectScenesEqual(s, r);
  ASSERT_EQ(r.views.size(), 2u);
  for (size_t v = 0; v < 2; ++v) {
    const ViewRecord &a = s.views[v], &b = r.views[v];
    EXPECT_EQ(a.intrinsics.width, b.intrinsics.width);
    EXPECT_EQ(a.intrinsics.height, b.intrinsics.height);
    EXPECT_EQ(a.intrinsics.K, b.intrinsics.K);
    EXPECT_EQ(a.intrinsics.distortion, b.intrinsics.distortion);
    EXPECT_EQ(a.world_from_cam, b.world_from_cam);
    ExpectRasterEq(a.rgb, b.rgb, "rgb");
    ExpectRasterEq(a.depth, b.depth, "depth");
    ExpectRasterEq(a.depth_gt, b.depth_gt, "depth_gt");
    ExpectRasterEq(a.instance, b.instance, "instance");
    ExpectRasterEq(a.material, b.material, "material");
    ExpectHalfEq(a.normals, b.normals, "normals");
    ASSERT_EQ(a.labels_u8.size(), b.labels_u8.size());
    for (const auto& [name, raster] : a.labels_u8)
      ExpectRasterEq(raster, b.labels_u8.at(name), name);
    ExpectRasterEq(a.labels_u16.at("finger_angles"), b.labels_u16.at("finger_angles"), "angles");
    for (const auto& [name, raster] : a.scores) ExpectHalfEq(raster, b.scores.at(name), name);
  }
  // Nothing but the finished file is left in the folder.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(SceneIo, EmptySceneRoundTrip) {
  TempDir dir;
  SceneRecord s = MakeRecord(3);  // no objects: a scene where everything fell out
  s.objects.clear();
  s.views.resize(1);
  std::fill(s.views[0].instance.data.begin(), s.views[0].instance.data.end(), 0);
  s.config_yaml = "";
  WriteScene(dir.File("empty.h5"), s);
  const SceneRecord r = ReadScene(dir.File("empty.h5"));
  ExpectScenesEqual(s, r);
  EXPECT_EQ(r.views.size(), 1u);
  EXPECT_TRUE(r.objects.empty());
}

TEST(SceneIo, MetadataOnlyRead) {
  TempDir dir;
  const SceneRecord s = MakeRecord(2);
  WriteScene(dir.File("s.h5"), s);
  SceneReadOptions options;
  options.images = false;
  const SceneRecord r = ReadScene(dir.File("s.h5"), options);
  ExpectScenesEqual(s, r);
  ASSERT_EQ(r.views.size(), 2u);
  EXPECT_EQ(r.views[1].world_from_cam, s.views[1].world_from_cam);
  EXPECT_TRUE(r.views[0].rgb.empty());
  EXPECT_TRUE(r.views[0].labels_u8.empty());
}

TEST(SceneIo, SameRecordSameBytesWhateverTheThreads) {
  TempDir dir;
  const SceneRecord s = MakeRecord(3);
  SceneWriteOptions one, many;
  one.compression_threads = 1;
  many.compression_threads = 4;
  WriteScene(dir.File("a.h5"), s, one);
  WriteScene(dir.File("b.h5"), s, many);
  const std::string a = ReadBytes(dir.File("a.h5")), b = ReadBytes(dir.File("b.h5"));
  EXPECT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "files differ: " << a.size() << " vs " << b.size() << " bytes";
  // A different record gives different bytes (the comparison can fail).
  SceneRecord t = s;
  t.views[0].rgb.data[5] ^= 1;
  WriteScene(dir.File("c.h5"), t, one);
  EXPECT_FALSE(a == ReadBytes(dir.File("c.h5")));
}

TEST(SceneIo, CompressionLevelsReadBack) {
  TempDir dir;
  const SceneRecord s = MakeRecord(4);
  SceneWriteOptions none, best;
  none.deflate_level = 0;
  best.deflate_level = 9;
  WriteScene(dir.File("raw.h5"), s, none);
  WriteScene(dir.File("best.h5"), s, best);
  for (const char* f : {"raw.h5", "best.h5"}) {
    const SceneRecord r = ReadScene(dir.File(f));
    ExpectRasterEq(s.views[0].rgb, r.views[0].rgb, f);
    ExpectRasterEq(s.views[0].labels_u8.at("finger"), r.views[0].labels_u8.at("finger"), f);
  }
  SceneWriteOptions bad;
  bad.deflate_level = 12;
  EXPECT_THROW(WriteScene(dir.File("bad.h5"), s, bad), WorkError);
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad.h5")));
}

TEST(SceneIo, RefusesOtherFormatVersionsSayingWhy) {
  TempDir dir;
  SceneRecord s = MakeRecord(5);
  s.format_version = kFormatVersion + 1;
  WriteScene(dir.File("future.h5"), s);
  try {
    ReadScene(dir.File("future.h5"));
    ADD_FAILURE() << "accepted a newer format_version";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("future.h5"), std::string::npos) << what;
    EXPECT_NE(what.find("format_version " + std::to_string(kFormatVersion + 1)), std::string::npos)
        << what;
    EXPECT_NE(what.find("reads format_version " + std::to_string(kFormatVersion)),
              std::string::npos)
        << what;
  }
}

// Each damaged record is written as-is (the writer stores what it is given) and must be
// refused by the reader, naming the file and the dataset (issue 16 item 4).
TEST(SceneIo, ReaderRefusesInconsistentScenesNamingTheDataset) {
  TempDir dir;
  const double nan = std::nan("");
  struct Case {
    const char* name;
    std::function<void(SceneRecord*)> damage;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"K all zero", [](SceneRecord* s) { s->views[1].intrinsics.K.setZero(); },
       "/views/001/K: fx 0, fy 0"},
      {"K nan", [&](SceneRecord* s) { s->views[0].intrinsics.K(0, 0) = nan; },
       "/views/000/K: fx nan"},
      {"negative fy", [](SceneRecord* s) { s->views[0].intrinsics.K(1, 1) = -50; },
       "expected focal lengths > 0"},
      {"K last row", [](SceneRecord* s) { s->views[0].intrinsics.K(2, 2) = 0.5; },
       "/views/000/K: is not an upper-triangular"},
      {"distortion inf", [](SceneRecord* s) { s->views[0].intrinsics.distortion[2] = INFINITY; },
       "/views/000/distortion"},
      {"camera pose nan", [&](SceneRecord* s) { s->views[1].world_from_cam(0, 3) = nan; },
       "/views/001/world_from_cam: has a NaN"},
      {"camera pose scaled", [](SceneRecord* s) { s->views[0].world_from_cam(1, 1) = 2; },
       "/views/000/world_from_cam: is not a rigid transform"},
      {"camera pose mirrored", [](SceneRecord* s) { s->views[0].world_from_cam(2, 2) = -1; },
       "is not a rigid transform"},
      {"camera far away", [](SceneRecord* s) { s->views[0].world_from_cam(0, 3) = 1e300; },
       "/views/000/world_from_cam: translates by more than"},
      {"tiny fx", [](SceneRecord* s) { s->views[1].intrinsics.K(0, 0) = 1e-300; },
       "/views/001/K: fx 1e-300"},
      {"huge scale", [](SceneRecord* s) { s->objects[0].scale = 1e300; }, "/objects/scale[0]"},
      {"object pose nan", [&](SceneRecord* s) { s->objects[2].world_from_object(1, 2) = nan; },
       "/objects/world_from_object[2] (object_2): has a NaN"},
      {"bin pose", [](SceneRecord* s) { s->bin.world_from_bin(3, 0) = 1; }, "/bin/world_from_bin"},
      {"mass nan", [&](SceneRecord* s) { s->objects[0].mass_kg = nan; }, "/objects/mass_kg[0]"},
      {"scale zero", [](SceneRecord* s) { s->objects[1].scale = 0; }, "/objects/scale[1]"},
      {"bin size", [](SceneRecord* s) { s->bin.inner_size_m.y() = -0.3; }, "/bin/inner_size"},
      {"100x7 depth_gt",
       [](SceneRecord* s) { s->views[0].depth_gt = Raster<float>(7, 100, 1, 0.5f); },
       "/views/000/depth_gt: is 100x7 but the view is 30x40"},
      {"10x10 suction label",
       [](SceneRecord* s) { s->views[1].labels_u8["suction"] = Raster<uint8_t>(10, 10); },
       "/views/001/labels/suction: is 10x10"},
      {"10x10 score", [](SceneRecord* s) { s->views[1].scores["seal"] = Raster<float>(10, 10); },
       "/views/001/scores/seal: is 10x10"},
      {"deleted depth", [](SceneRecord* s) { s->views[1].depth = Raster<float>(); },
       "/views/001/depth: is missing"},
      {"deleted rgb", [](SceneRecord* s) { s->views[0].rgb = Raster<uint8_t>(); },
       "/views/000/rgb: is missing"},
      {"deleted instance", [](SceneRecord* s) { s->views[1].instance = Raster<uint16_t>(); },
       "/views/001/instance: is missing"},
      {"instance beyond objects", [](SceneRecord* s) { s->views[0].instance.at(3, 4) = 9; },
       "/views/000/instance: holds instance id 9 but the scene has 3 object(s)"},
      {"material class", [](SceneRecord* s) { s->views[0].material.at(0, 0) = 7; },
       "/views/000/material: holds 7"},
      {"suction class",
       [](SceneRecord* s) {
         s->views[1].labels_u8["suction"] = Raster<uint8_t>(40, 30, 1, kLabelFailure);
         s->views[1].labels_u8["suction"].at(5, 2) = 7;
       },
       "/views/001/labels/suction: pixel (u 5, v 2) holds 7 (expected a label class"},
      {"suction mode",
       [](SceneRecord* s) {
         s->views[0].labels_u8["suction_mode"] = Raster<uint8_t>(40, 30, 1, 3);
       },
       "/views/000/labels/suction_mode: pixel (u 0, v 0) holds 3 (expected 0 none"},
      {"angle bit 12",
       [](SceneRecord* s) {
         s->views[0].labels_u16["finger_angles"] = Raster<uint16_t>(40, 30, 1, 0);
         s->views[0].labels_u16["finger_angles"].at(39, 29) = 1 << 12;
       },
       "/views/000/labels/finger_angles: pixel (u 39, v 29) holds 4096"},
      {"zero views", [](SceneRecord* s) { s->views.clear(); }, "/views: holds no views"},
      {"zero width",
       [](SceneRecord* s) {
         s->views[0].intrinsics.width = 0;
         const CameraIntrinsics k = s->views[0].intrinsics;
         s->views[0] = ViewRecord();
         s->views[0].intrinsics = k;
       },
       "/views/000: size 0x30"},
  };
  for (const Case& c : cases) {
    SceneRecord s = MakeRecord(11);
    c.damage(&s);
    const std::string path = dir.File(std::string("bad.h5"));
    WriteScene(path, s);
    try {
      ReadScene(path);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << c.name << ": " << msg;
      EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": " << msg;
    }
  }
  // A capture scene (bingrasp-reproject --hdf5): no objects, no geometry rasters, is fine.
  SceneRecord capture = MakeRecord(12);
  capture.objects.clear();
  for (ViewRecord& v : capture.views) {
    v.depth_gt = {};
    v.instance = {};
    v.normals = {};
    v.material = {};
  }
  WriteScene(dir.File("capture.h5"), capture);
  EXPECT_EQ(ReadScene(dir.File("capture.h5")).views.size(), 2u);
}

TEST(SceneIo, UnreadableFileIsNotCalledNotHdf5) {
  TempDir dir;
  std::filesystem::create_directories(dir.File("folder.h5"));
  try {
    ReadScene(dir.File("folder.h5"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  if (geteuid() == 0) GTEST_SKIP() << "root reads any file: permission case checked by non-root";
  WriteScene(dir.File("locked.h5"), MakeRecord(4));
  std::filesystem::permissions(dir.File("locked.h5"), std::filesystem::perms::none);
  try {
    ReadScene(dir.File("locked.h5"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("Permission denied"), std::string::npos) << e.what();
  }
}

TEST(SceneIo, BadFilesAreInputErrors) {
  TempDir dir;
  EXPECT_THROW(ReadScene(dir.File("missing.h5")), InputError);
  WriteText(dir.File("text.h5"), "this is not HDF5\n");
  try {
    ReadScene(dir.File("text.h5"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
  // A truncated scene file.
  WriteScene(dir.File("whole.h5"), MakeRecord(6));
  std::string bytes = ReadBytes(dir.File("whole.h5"));
  WriteText(dir.File("cut.h5"), bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(ReadScene(dir.File("cut.h5")), InputError);
  // Unwritable destination: WorkError, nothing left behind.
  EXPECT_THROW(WriteScene(dir.File("no/such/folder/s.h5"), MakeRecord(6)), WorkError);
}

TEST(SceneIo, RewriteLabelsKeepsImagesAndEqualsAFreshWrite) {
  TempDir dir;
  SceneRecord s = MakeRecord(7);
  WriteScene(dir.File("s.h5"), s);
  SceneRecord relabel = s;
  for (auto& v : relabel.views) {
    v.labels_u8.erase("region");
    v.labels_u8["suction"].data.assign(v.labels_u8["suction"].data.size(), 1);
    v.scores["seal"].data.assign(v.scores["seal"].data.size(), 0.5f);
  }
  RewriteSceneLabels(dir.File("s.h5"), relabel);
  const SceneRecord r = ReadScene(dir.File("s.h5"));
  ExpectRasterEq(s.views[0].rgb, r.views[0].rgb, "rgb kept");
  EXPECT_EQ(r.views[0].labels_u8.count("region"), 0u);
  EXPECT_EQ(r.views[1].labels_u8.at("suction").data[7], 1);
  EXPECT_EQ(r.views[1].scores.at("seal").data[3], 0.5f);
  WriteScene(dir.File("fresh.h5"), relabel);
  EXPECT_TRUE(ReadBytes(dir.File("s.h5")) == ReadBytes(dir.File("fresh.h5")));
  SceneRecord wrong = relabel;
  wrong.views.pop_back();
  EXPECT_THROW(RewriteSceneLabels(dir.File("s.h5"), wrong), InputError);
}

TEST(SceneIo, ConcurrentWritersAndReaders) {
  TempDir dir;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      const SceneRecord s = MakeRecord(100 + t);
      const std::string path = dir.File("t" + std::to_string(t) + ".h5");
      for (int k = 0; k < 3; ++k) {
        WriteScene(path, s);
        const SceneRecord r = ReadScene(path);
        ASSERT_EQ(r.views[0].rgb.data, s.views[0].rgb.data);
      }
    });
  }
  for (auto& t : threads) t.join();
}

TEST(Float16, KnownValuesAndRoundTrip) {
  EXPECT_EQ(FloatToHalf(1.0f), 0x3C00);
  EXPECT_EQ(FloatToHalf(-2.0f), 0xC000);
  EXPECT_EQ(FloatToHalf(65504.0f), 0x7BFF);
  EXPECT_EQ(FloatToHalf(1e6f), 0x7C00);                   // overflow -> inf
  EXPECT_EQ(FloatToHalf(std::ldexp(1.0f, -24)), 0x0001);  // smallest subnormal
  EXPECT_EQ(FloatToHalf(1e-9f), 0x0000);
  EXPECT_EQ(FloatToHalf(1.0f + std::ldexp(1.0f, -11)), 0x3C00);  // tie rounds to even
  EXPECT_EQ(FloatToHalf(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3C02);
  EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(NAN))));
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = HalfToFloat(static_cast<uint16_t>(h));
    if (std::isnan(f)) continue;
    ASSERT_EQ(FloatToHalf(f), h) << std::hex << h;
  }
}

TEST(Dataset, ManifestRoundTripAndScenePaths) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "scenes");
  DatasetManifest m;
  m.generator_version = "0.1.0";
  m.git_sha = "abc";
  m.seed = 18446744073709551615ull;
  m.config_yaml = "a: 1\n";
  m.objects_manifest = "samples/objects.yaml";
  m.num_scenes = 2;
  m.num_views = 6;
  m.scene_files = {SceneFileName(1), SceneFileName(0)};
  m.json_extra = R"({"counts": {"objects": 31}})";
  EXPECT_EQ(SceneFileName(42), "scenes/scene_000042.h5");
  WriteScene(dir.File(SceneFileName(0)), MakeRecord(8));
  WriteScene(dir.File(SceneFileName(1)), MakeRecord(9));
  WriteDatasetManifest(dir.path().string(), m);
  const DatasetManifest r = ReadDatasetManifest(dir.path().string());
  EXPECT_EQ(r.seed, m.seed);
  EXPECT_EQ(r.config_yaml, m.config_yaml);
  EXPECT_EQ(r.num_views, 6);
  EXPECT_EQ(r.scene_files, (std::vector<std::string>{SceneFileName(0), SceneFileName(1)}));
  EXPECT_NE(r.json_extra.find("\"objects\":31"), std::string::npos) << r.json_extra;
  const auto paths = ResolveScenePaths(dir.path().string());
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(std::filesystem::path(paths[0]).filename(), "scene_000000.h5");
  EXPECT_EQ(ResolveScenePaths(paths[1]), std::vector<std::string>{paths[1]});
  // Without dataset.json the folder's scenes/*.h5 are listed.
  std::filesystem::remove(dir.File("dataset.json"));
  EXPECT_EQ(ResolveScenePaths(dir.path().string()).size(), 2u);
  TempDir empty;
  EXPECT_THROW(ResolveScenePaths(empty.path().string()), InputError);
  EXPECT_THROW(ResolveScenePaths(empty.File("nothing")), InputError);
  EXPECT_THROW(ReadDatasetManifest(empty.path().string()), InputError);
  WriteText(empty.File("dataset.json"), "{ not json");
  EXPECT_THROW(ReadDatasetManifest(empty.path().string()), InputError);
}

}  // namespace
}  // namespace bingrasp
