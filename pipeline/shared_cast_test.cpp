// One primary cast for render and labels (issue 15 item 11, issue 14): the labels come from
// the very hits behind the rendered instance and depth_gt maps, and re-labelling casts them
// again bit for bit; the stored normals are the ones the labels use.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <functional>
#include <map>

#include "annotate/annotate.h"
#include "annotate/suction.h"
#include "annotate/test_scenes.h"
#include "formats/labels.h"
#include "formats/primitives.h"
#include "gen/render.h"
#include "gen/sensor.h"

namespace bingrasp {
namespace {

using testing_scenes::TestScene;
using testing_scenes::TopDownView;
using testing_scenes::Translation;

// Views from above, tilted, at poses whose rays graze the spheres' and cylinders' silhouettes.
std::vector<ViewPose> GrazingPoses() {
  std::vector<ViewPose> poses;
  for (int k = 0; k < 3; ++k) {
    ViewRecord v = TopDownView({0.01 * k, -0.2 + 0.07 * k, 0.55}, 240, 180, 260.0 + 13 * k);
    const Eigen::Matrix3d tilt =
        Eigen::AngleAxisd(0.35 - 0.2 * k, Eigen::Vector3d::UnitX()).toRotationMatrix();
    v.world_from_cam.topLeftCorner<3, 3>() = tilt * v.world_from_cam.topLeftCorner<3, 3>();
    ViewPose pose;
    pose.intrinsics = v.intrinsics;
    pose.world_from_cam = v.world_from_cam;
    poses.push_back(pose);
  }
  return poses;
}

TEST(SharedCast, LabelsComeFromTheRenderedHitsLabelZeroExactlyWhereInstanceIsZero) {
  TestScene scene;
  scene.Add("ball", MakeSphere(0.03, 24, 48), 0.1, Translation(-0.05, 0.0, 0.03));
  scene.Add("can", MakeCylinder(0.025, 0.1, 40), 0.2, Translation(0.06, 0.02, 0.0));
  scene.Add("small", MakeSphere(0.012, 16, 32), 0.02, Translation(0.0, -0.06, 0.05));
  const SceneGeometry& g = scene.Build();
  RenderOptions render;
  const RenderAppearance appearance = SampleAppearance(g, render, 5, 0);
  SensorOptions sensor;
  for (const ViewPose& pose : GrazingPoses()) {
    ViewRecord view;
    PrimaryCast primary;
    RenderView(g, appearance, pose, render, sensor, 5, 0, 0, 2, &view, nullptr, &primary);
    // Re-labelling casts again: bit-identical hits to the render's.
    const SurfaceMap again =
        CastPrimary(g, view.intrinsics, view.world_from_cam, ApproachReference::kCameraAxis, 2);
    ASSERT_EQ(again.hits.size(), primary.hits.size());
    int differ = 0;
    for (size_t i = 0; i < primary.hits.size(); ++i) {
      differ += again.hits[i].id != primary.hits[i].id || again.hits[i].t != primary.hits[i].t ||
                again.point_world[i] != primary.point_world[i];
    }
    EXPECT_EQ(differ, 0) << "pixels whose re-cast differs from the render's primary hit";
    ViewRecord shared = view, recast = view;
    AnnotateView(g, GripperModel(), AnnotateOptions(), 2, &shared, nullptr, &primary);
    AnnotateView(g, GripperModel(), AnnotateOptions(), 2, &recast);
    int objects = 0;
    for (int v = 0; v < view.instance.height; ++v) {
      for (int u = 0; u < view.instance.width; ++u) {
        const bool object = view.instance.at(u, v) != 0;
        objects += object;
        for (const char* name : {"suction", "finger"}) {
          ASSERT_EQ(shared.labels_u8.at(name).at(u, v) != kLabelBackground, object)
              << name << " at (" << u << ", " << v << ")";
        }
      }
    }
    EXPECT_GT(objects, 1000);
    for (const char* name : {"suction", "suction_mode", "finger", "finger_push", "region"}) {
      EXPECT_EQ(shared.labels_u8.at(name).data, recast.labels_u8.at(name).data) << name;
    }
    // The stored normals are the ones the labels use (SurfaceNormalAt, camera frame).
    EXPECT_EQ(shared.normals.data, recast.normals.data);
    const Eigen::Matrix3d cam_from_world = view.world_from_cam.topLeftCorner<3, 3>().transpose();
    const Eigen::Vector3d eye = view.world_from_cam.topRightCorner<3, 1>();
    int checked = 0;
    for (int v = 0; v < again.height; v += 7) {
      for (int u = 0; u < again.width; u += 7) {
        const RayHit& hit = again.at(u, v);
        if (!hit.hit()) continue;
        const Eigen::Vector3d p = again.point_world[v * again.width + u].cast<double>();
        const Eigen::Vector3d n =
            cam_from_world * SurfaceNormalAt(g, AnnotateOptions(), hit, (p - eye).normalized());
        for (int k = 0; k < 3; ++k) {
          ASSERT_EQ(shared.normals.at(u, v, k), static_cast<float>(n[k])) << u << " " << v;
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 100);
  }
}

// AnnotateScene labels views side by side when it has several threads (one thread each, the
// views left over on all of them) and keeps its primaries per view: every map is the same
// bytes as one view after the other on one thread, whatever the thread count does meanwhile.
TEST(SharedCast, ViewsSideBySideLabelLikeOneAfterTheOther) {
  TestScene scene;
  scene.Add("ball", MakeSphere(0.03, 24, 48), 0.1, Translation(-0.05, 0.0, 0.03));
  scene.Add("can", MakeCylinder(0.025, 0.1, 40), 0.2, Translation(0.06, 0.02, 0.0));
  scene.Add("box", MakeBox({0.05, 0.04, 0.03}), 0.1, Translation(0.0, -0.07, 0.015));
  const SceneGeometry& g = scene.Build();
  RenderOptions render;
  const RenderAppearance appearance = SampleAppearance(g, render, 5, 0);
  SensorOptions sensor;
  std::vector<ViewPose> poses = GrazingPoses();
  for (const ViewPose& pose : GrazingPoses()) poses.push_back(pose);  // 6 views
  SceneRecord rendered;
  std::vector<PrimaryCast> primaries(poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    ViewRecord view;
    RenderView(g, appearance, poses[k], render, sensor, 5, 0, static_cast<int>(k), 2, &view,
               nullptr, &primaries[k]);
    rendered.views.push_back(view);
  }
  SceneRecord one = rendered;
  std::vector<PrimaryCast> one_primaries = primaries;
  std::map<std::string, double> one_seconds;
  AnnotateScene(g, GripperModel(), AnnotateOptions(), 1, &one, &one_primaries, &one_seconds);
  // 2 threads: 6 views side by side; 4 threads: 4 side by side, 2 left over on 4 threads each;
  // a count that grows from 1 (as a run's idle workers join): 1 view alone, then the rest.
  int asked = 0;
  const std::vector<std::function<int()>> counts = {[] { return 2; }, [] { return 4; },
                                                    [&asked] { return asked++ == 0 ? 1 : 3; }};
  for (size_t c = 0; c < counts.size(); ++c) {
    SceneRecord many = rendered;
    std::vector<PrimaryCast> many_primaries = primaries;
    std::map<std::string, double> many_seconds;
    AnnotateScene(g, GripperModel(), AnnotateOptions(), counts[c], &many, &many_primaries,
                  &many_seconds);
    ASSERT_EQ(many.views.size(), one.views.size());
    for (size_t k = 0; k < one.views.size(); ++k) {
      const ViewRecord& a = one.views[k];
      const ViewRecord& b = many.views[k];
      EXPECT_EQ(a.labels_u8.size(), b.labels_u8.size());
      for (const auto& [name, map] : a.labels_u8) {
        EXPECT_EQ(map.data, b.labels_u8.at(name).data) << name << ", view " << k << ", case " << c;
      }
      for (const auto& [name, map] : a.labels_u16) {
        EXPECT_EQ(map.data, b.labels_u16.at(name).data) << name << ", view " << k;
      }
      for (const auto& [name, map] : a.scores) {
        EXPECT_EQ(map.data, b.scores.at(name).data) << name << ", view " << k;
      }
      EXPECT_EQ(a.normals.data, b.normals.data) << "view " << k;
    }
    // Every labeler's time is counted, from every view.
    for (const char* name : {"finger", "suction", "region", "normals"}) {
      EXPECT_GT(many_seconds[name], 0.0) << name;
    }
  }
  int success = 0;
  for (const ViewRecord& v : one.views) {
    for (uint8_t l : v.labels_u8.at("suction").data) success += l == kLabelSuccess;
  }
  EXPECT_GT(success, 1000);
}

}  // namespace
}  // namespace bingrasp
