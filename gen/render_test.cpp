#include "gen/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "formats/error.h"
#include "gen/render_test_util.h"
#include "gen/shading.h"

namespace bingrasp {
namespace {

using testing_util::DownView;
using testing_util::FlatBox;
using testing_util::QuietOptions;
using testing_util::TestScene;
using testing_util::Translation;

SensorOptions NoSensor() {
  SensorOptions s;
  s.profile = "none";
  return s;
}

// A 3 m x 3 m slab whose top is at z = top_z (above the bin walls, so it fills the view).
void AddFloorSlab(TestScene* scene, double top_z, const Eigen::Vector3f& colour) {
  const int slab = scene->AddAsset(FlatBox({3.0, 3.0, 0.02}), colour);
  scene->AddObject(slab, Translation(0, 0, top_z - 0.01));
}

TEST(RenderTest, PlaneDepthIsExactZDepthAtEveryPixel) {
  TestScene scene;
  AddFloorSlab(&scene, 0.3, {0.7f, 0.7f, 0.7f});
  scene.Build();
  // Straight down, off-centre principal point: z-depth is 0.6 m at every pixel.
  ViewPose pose = DownView({0.02, -0.01, 0.9}, 300.0, 250.0);
  ViewRecord view;
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, QuietOptions(), 1, 0), pose,
             QuietOptions(), NoSensor(), 1, 0, 0, 2, &view);
  double worst = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      ASSERT_EQ(view.instance.at(u, v), 1) << u << "," << v;
      worst = std::max(worst, std::abs(view.depth_gt.at(u, v) - 0.6));
      ASSERT_EQ(view.depth.at(u, v), view.depth_gt.at(u, v));
      ASSERT_NEAR(view.normals.at(u, v, 2), -1.0f, 1e-5f);  // faces the camera (-z_cam)
      ASSERT_EQ(view.material.at(u, v), 0);
    }
  }
  EXPECT_LT(worst, 1e-4);
  // Tilted 15 deg about the camera x axis: z-depth of the plane z = 0.3 is
  // h / (n_cam . K^-1 [u v 1]) with n_cam the plane normal (towards the camera) in cam.
  const double tilt = 15.0 * M_PI / 180;
  const Eigen::Vector3d eye(0, 0, 0.9);
  pose.world_from_cam = LookAt(eye, eye + Eigen::Vector3d(0, std::sin(tilt), -std::cos(tilt)), 0.0);
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, QuietOptions(), 1, 0), pose,
             QuietOptions(), NoSensor(), 1, 0, 0, 2, &view);
  const Eigen::Vector3d up_in_cam =
      pose.world_from_cam.topLeftCorner<3, 3>().transpose() * Eigen::Vector3d::UnitZ();
  worst = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d ray((u - 300.0) / 615, (v - 250.0) / 615, 1.0);
      const double expected = 0.6 / -up_in_cam.dot(ray);
      worst = std::max(worst, std::abs(view.depth_gt.at(u, v) - expected));
    }
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(RenderTest, BoxMaskAreaMatchesProjection) {
  TestScene scene;
  AddFloorSlab(&scene, 0.3, {0.5f, 0.5f, 0.5f});
  const int box = scene.AddAsset(FlatBox({0.2, 0.12, 0.05}), {0.8f, 0.2f, 0.2f});
  scene.AddObject(box, Translation(0.013, -0.007, 0.325, 0.5));  // top at z = 0.35
  scene.Build();
  const double distance = 0.5;  // camera to the box top
  ViewRecord view;
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, QuietOptions(), 3, 0),
             DownView({0, 0, 0.35 + distance}), QuietOptions(), NoSensor(), 3, 0, 0, 2, &view);
  int pixels = 0;
  for (uint16_t id : view.instance.data) pixels += id == 2;
  const double expected = (615 * 0.2 / distance) * (615 * 0.12 / distance);
  EXPECT_NEAR(pixels, expected, 0.01 * expected);
}

TEST(RenderTest, PacketPathEqualsSingleRayPath) {
  TestScene scene;
  const int a = scene.AddAsset(FlatBox({0.07, 0.05, 0.03}), {0.3f, 0.6f, 0.2f});
  const int b = scene.AddAsset(FlatBox({0.12, 0.03, 0.03}), {0.2f, 0.3f, 0.8f});
  for (int i = 0; i < 20; ++i) {
    const double s = 0.7 * i;
    Eigen::Matrix4d pose =
        Translation(0.15 * std::cos(s), 0.1 * std::sin(1.3 * s), 0.017 + 0.011 * i, s);
    pose.topLeftCorner<3, 3>() =
        pose.topLeftCorner<3, 3>() *
        Eigen::AngleAxisd(0.4 * i, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
    scene.AddObject(i % 2 ? a : b, pose);
  }
  scene.Build();
  ViewPose pose = DownView({0.03, 0.02, 0.62});
  pose.world_from_cam = LookAt({0.1, -0.05, 0.6}, {0.0, 0.01, 0.0}, 0.3);
  Raster<float> depth_packet, depth_single;
  Raster<uint16_t> inst_packet, inst_single;
  RenderDepthInstance(*scene.geometry, pose, 2, &depth_packet, &inst_packet, false);
  RenderDepthInstance(*scene.geometry, pose, 1, &depth_single, &inst_single, true);
  ASSERT_EQ(depth_packet.data.size(), depth_single.data.size());
  int objects = 0, bin = 0;
  for (size_t i = 0; i < depth_packet.data.size(); ++i) {
    ASSERT_EQ(depth_packet.data[i], depth_single.data[i]) << "pixel " << i;
    ASSERT_EQ(inst_packet.data[i], inst_single.data[i]) << "pixel " << i;
    objects += inst_packet.data[i] != 0;
    bin += inst_packet.data[i] == 0 && depth_packet.data[i] > 0;
  }
  EXPECT_GT(objects, 10000);
  EXPECT_GT(bin, 10000);
}

TEST(RenderTest, SameSeedSameBytesWhateverTheThreads) {
  TestScene scene;
  const int a = scene.AddAsset(FlatBox({0.07, 0.05, 0.03}), {0.3f, 0.6f, 0.2f});
  for (int i = 0; i < 6; ++i) {
    scene.AddObject(a, Translation(0.05 * i - 0.12, 0.03 * (i % 3), 0.015, 0.3 * i),
                    i == 4 ? MaterialClass::kTransparent
                           : (i == 5 ? MaterialClass::kMetallic : MaterialClass::kOther));
  }
  scene.Build();
  const RenderOptions options;  // defaults: noise, blur, exposure, area lights all random
  SensorOptions sensor;         // l515
  CameraOptions camera;
  camera.views = 2;
  const auto poses = SampleViews(camera, scene.record.bin, 42, 5);
  ViewRecord one, two, three, other_seed;
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, 42, 5), poses[1], options,
             sensor, 42, 5, 1, 1, &one);
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, 42, 5), poses[1], options,
             sensor, 42, 5, 1, 2, &two);
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, 42, 5), poses[1], options,
             sensor, 42, 5, 1, 3, &three);
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, 43, 5), poses[1], options,
             sensor, 43, 5, 1, 2, &other_seed);
  for (const ViewRecord* v : {&two, &three}) {
    EXPECT_EQ(one.rgb.data, v->rgb.data);
    EXPECT_EQ(one.depth.data, v->depth.data);
    EXPECT_EQ(one.depth_gt.data, v->depth_gt.data);
    EXPECT_EQ(one.instance.data, v->instance.data);
    EXPECT_EQ(one.normals.data, v->normals.data);
    EXPECT_EQ(one.material.data, v->material.data);
  }
  EXPECT_NE(one.rgb.data, other_seed.rgb.data);
  EXPECT_NE(one.depth.data, other_seed.depth.data);
  EXPECT_EQ(one.depth_gt.data, other_seed.depth_gt.data);  // same geometry and camera
}

// Mean sRGB colour of the pixels in the window [u0, u1) x [v0, v1).
Eigen::Vector3d MeanRgb(const ViewRecord& view, int u0, int v0, int u1, int v1) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u, ++n)
      for (int c = 0; c < 3; ++c) sum[c] += view.rgb.at(u, v, c);
  return sum / n;
}

TEST(RenderTest, TransparentObjectShowsTheBackgroundColour) {
  TestScene scene;
  AddFloorSlab(&scene, 0.3, {0.9f, 0.1f, 0.1f});  // red floor
  const int glass = scene.AddAsset(FlatBox({0.2, 0.2, 0.05}), {0.95f, 0.95f, 0.95f});
  scene.AddObject(glass, Translation(0, 0, 0.33), MaterialClass::kTransparent);
  scene.Build();
  RenderOptions options = QuietOptions();
  options.procedural_texture_prob = 0;
  options.hue_jitter_deg = options.saturation_jitter = options.value_jitter = 0;
  RenderAppearance look = SampleAppearance(*scene.geometry, options, 7, 0);
  ViewRecord view;
  RenderView(*scene.geometry, look, DownView({0, 0, 0.9}), options, NoSensor(), 7, 0, 0, 2, &view);
  // The glass covers the image centre: the mask sees it, the RGB sees red through it.
  ASSERT_EQ(view.instance.at(320, 240), 2);
  EXPECT_EQ(view.material.at(320, 240), static_cast<uint8_t>(MaterialClass::kTransparent));
  EXPECT_NEAR(view.depth_gt.at(320, 240), 0.545, 1e-4);  // the glass top
  const Eigen::Vector3d through = MeanRgb(view, 300, 220, 340, 260);
  const Eigen::Vector3d outside = MeanRgb(view, 10, 10, 40, 40);
  // The floor is 9x redder than green or blue; 1.5x survives any glass tint and shading.
  EXPECT_GT(through[0], 1.5 * through[1]) << through.transpose();
  EXPECT_GT(through[0], 1.5 * through[2]) << through.transpose();
  EXPECT_GT(through[0], 40) << through.transpose();
  EXPECT_GT(outside[0], 1.5 * outside[1]) << outside.transpose();
  // An opaque white box in the same place hides the red.
  TestScene opaque;
  AddFloorSlab(&opaque, 0.3, {0.9f, 0.1f, 0.1f});
  const int white = opaque.AddAsset(FlatBox({0.2, 0.2, 0.05}), {0.95f, 0.95f, 0.95f});
  opaque.AddObject(white, Translation(0, 0, 0.33));
  opaque.Build();
  RenderView(*opaque.geometry, SampleAppearance(*opaque.geometry, options, 7, 0),
             DownView({0, 0, 0.9}), options, NoSensor(), 7, 0, 0, 2, &view);
  const Eigen::Vector3d white_box = MeanRgb(view, 300, 220, 340, 260);
  EXPECT_LT(white_box[0], 1.3 * white_box[1]) << white_box.transpose();
}

TEST(RenderTest, MetallicSurfacesMirrorTheirSurroundings) {
  // Looking straight down, a mirror sees what is above it: only the background. Changing
  // the background changes a metal plate, not a matte one.
  RenderOptions options = QuietOptions();
  auto centre_red = [&](MaterialClass material, float background) {
    TestScene scene;
    AddFloorSlab(&scene, 0.3, {0.5f, 0.5f, 0.5f});
    const int plate = scene.AddAsset(FlatBox({0.3, 0.3, 0.01}), {0.8f, 0.8f, 0.8f});
    scene.AddObject(plate, Translation(0, 0, 0.305), material);
    scene.Build();
    RenderAppearance look = SampleAppearance(*scene.geometry, options, 9, 0);
    look.background_rgb = Eigen::Vector3f(background, 0, 0);
    ViewRecord view;
    RenderView(*scene.geometry, look, DownView({0, 0, 0.9}), options, NoSensor(), 9, 0, 0, 2,
               &view);
    EXPECT_EQ(view.material.at(320, 240), static_cast<uint8_t>(material));
    return MeanRgb(view, 310, 230, 330, 250)[0];
  };
  EXPECT_GT(centre_red(MaterialClass::kMetallic, 1.0f),
            centre_red(MaterialClass::kMetallic, 0.0f) + 60);
  EXPECT_EQ(centre_red(MaterialClass::kOther, 1.0f), centre_red(MaterialClass::kOther, 0.0f));
}

TEST(RenderTest, CameraViewsFollowTheOptions) {
  CameraOptions o;
  BinRecord bin;
  const auto views = SampleViews(o, bin, 11, 3);
  ASSERT_EQ(views.size(), 8u);
  const auto again = SampleViews(o, bin, 11, 3);
  for (size_t k = 0; k < views.size(); ++k) {
    const ViewPose& v = views[k];
    EXPECT_EQ(v.world_from_cam, again[k].world_from_cam);
    EXPECT_EQ(v.intrinsics.width, 640);
    EXPECT_DOUBLE_EQ(v.intrinsics.fx(), 615);
    const Eigen::Vector3d eye = v.world_from_cam.topRightCorner<3, 1>();
    const Eigen::Vector3d axis = v.world_from_cam.block<3, 1>(0, 2);
    const double tilt_deg = std::acos(-axis.z()) * 180 / M_PI;
    EXPECT_LE(tilt_deg, o.tilt_max_deg + 1e-9);
    // The optical axis meets the floor within the look-at jitter of its centre.
    const Eigen::Vector3d hit = eye + axis * (-eye.z() / axis.z());
    EXPECT_LE(std::abs(hit.x()), o.look_at_jitter_m + 1e-9);
    EXPECT_LE(std::abs(hit.y()), o.look_at_jitter_m + 1e-9);
    const double distance = (eye - hit).norm();
    EXPECT_GE(distance, o.distance_min_m - 1e-9);
    EXPECT_LE(distance, o.distance_max_m + 1e-9);
    // The frame must be orthonormal and right-handed.
    const Eigen::Matrix3d r = v.world_from_cam.topLeftCorner<3, 3>();
    EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
    EXPECT_NEAR(r.determinant(), 1, 1e-9);
    if (k > 0) EXPECT_NE(v.world_from_cam, views[k - 1].world_from_cam);
  }
  // View k is the same whatever the number of views.
  o.views = 3;
  EXPECT_EQ(SampleViews(o, bin, 11, 3)[2].world_from_cam, views[2].world_from_cam);
}

TEST(RenderTest, ConfigSectionsOfTheSampleParseAndRoundTrip) {
  const std::string root =
      std::getenv("BINGRASP_SOURCE_DIR") ? std::getenv("BINGRASP_SOURCE_DIR") : ".";
  const ConfigMap config = ConfigMap::LoadFile(root + "/samples/gen.yaml");
  const CameraOptions camera = CameraOptions::FromConfig(config.GetMap("camera"));
  const RenderOptions render = RenderOptions::FromConfig(config.GetMap("render"));
  const SensorOptions sensor = SensorOptions::FromConfig(config.GetMap("sensor"));
  EXPECT_EQ(camera.views, 8);
  EXPECT_EQ(sensor.profile, "l515");
  ConfigWriter w;
  w.BeginMap("camera");
  camera.Write(&w);
  w.EndMap();
  w.BeginMap("render");
  render.Write(&w);
  w.EndMap();
  w.BeginMap("sensor");
  sensor.Write(&w);
  w.EndMap();
  const ConfigMap again = ConfigMap::LoadString(w.Text(), "written");
  const CameraOptions camera2 = CameraOptions::FromConfig(again.GetMap("camera"));
  const RenderOptions render2 = RenderOptions::FromConfig(again.GetMap("render"));
  const SensorOptions sensor2 = SensorOptions::FromConfig(again.GetMap("sensor"));
  EXPECT_EQ(camera2.distance_max_m, camera.distance_max_m);
  EXPECT_EQ(camera2.roll_min_deg, camera.roll_min_deg);
  EXPECT_EQ(render2.lights_max, render.lights_max);
  EXPECT_EQ(render2.rgb_noise_max, render.rgb_noise_max);
  ConfigWriter w2;
  w2.BeginMap("sensor");
  sensor2.Write(&w2);
  w2.EndMap();
  EXPECT_NE(w.Text().find(w2.Text()), std::string::npos);  // the sensor block reads back
  // Only the chosen profile's block is written; another profile's block is refused.
  EXPECT_EQ(w2.Text().find("d435"), std::string::npos) << w2.Text();
  try {
    SensorOptions::FromConfig(
        ConfigMap::LoadString("profile: l515\nd435:\n  baseline_m: 0.05\n", "t.yaml"));
    ADD_FAILURE() << "another profile's block was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml:2: key 'd435'"), std::string::npos) << e.what();
  }
  // Strictness: a misspelt key and an absurd value are errors naming the key.
  EXPECT_THROW(CameraOptions::FromConfig(ConfigMap::LoadString("tilt_max_dg: 10\n", "t")),
               InputError);
  EXPECT_THROW(RenderOptions::FromConfig(ConfigMap::LoadString("lights: [1, 9]\n", "t")),
               InputError);
  EXPECT_THROW(SensorOptions::FromConfig(ConfigMap::LoadString("profile: l516\n", "t")),
               InputError);
  EXPECT_THROW(
      SensorOptions::FromConfig(ConfigMap::LoadString("l515:\n  sigma_base: 0.001\n", "t")),
      InputError);
}

}  // namespace
}  // namespace bingrasp
