// Label propagation on an analytic capture (boxes on a floor, exact depth from known poses).
#include "reproject/propagate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "formats/labels.h"
#include "formats/random.h"
#include "reproject/icp.h"
#include "testing/synthetic_scene.h"

namespace bingrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d Eye(double azimuth_deg, double elevation_deg, double radius_m) {
  const double a = azimuth_deg * kPi / 180, e = elevation_deg * kPi / 180;
  return {radius_m * std::cos(e) * std::sin(a), -radius_m * std::cos(e) * std::cos(a),
          radius_m * std::sin(e)};
}

const Eigen::Vector3d kLookAt(0.0, 0.02, 0.03);

struct Fixture {
  SyntheticScene scene = SyntheticScene::Default();
  CameraIntrinsics intrinsics = SyntheticIntrinsics();
  SyntheticView Render(const Eigen::Matrix4d& world_from_cam) const {
    return RenderSyntheticView(scene, intrinsics, world_from_cam);
  }
};

const Fixture& F() {
  static const Fixture* f = new Fixture;
  return *f;
}

const SyntheticView& Labelled() {
  static const SyntheticView* v = new SyntheticView(F().Render(LookAt(Eye(0, 55, 0.7), kLookAt)));
  return *v;
}

DepthView View(const SyntheticView& v) { return {v.intrinsics, &v.depth_m}; }

Eigen::Matrix4d LabelledFromTarget(const SyntheticView& labelled,
                                   const Eigen::Matrix4d& world_from_target) {
  return InverseRigid(labelled.world_from_cam) * world_from_target;
}

// Ground-truth comparison of a propagation result with the target view's true labels.
struct Agreement {
  int64_t non_ignored = 0, correct = 0;  // suction and finger maps together
  int64_t both_visible = 0, both_visible_ignored = 0;
  int64_t occluded = 0, occluded_ignored = 0, occluded_wrong = 0;
  double correct_share() const { return non_ignored ? double(correct) / non_ignored : 0; }
  double ignored_share() const {
    return both_visible ? double(both_visible_ignored) / both_visible : 0;
  }
};

Agreement Compare(const SyntheticView& labelled, const SyntheticView& target,
                  const PropagationResult& res) {
  Agreement a;
  const Eigen::Matrix4d labelled_from_world = InverseRigid(labelled.world_from_cam);
  const Eigen::Vector3d eye_l = labelled.world_from_cam.topRightCorner<3, 1>();
  const CameraIntrinsics& in = target.intrinsics;
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      const float z = target.depth_m.at(u, v);
      const uint8_t s = res.labels.suction.at(u, v), f = res.labels.finger.at(u, v);
      if (s != kLabelIgnore) {
        ++a.non_ignored;
        a.correct += s == target.labels.suction.at(u, v);
      }
      if (f != kLabelIgnore) {
        ++a.non_ignored;
        a.correct += f == target.labels.finger.at(u, v);
      }
      if (!(z > 0)) continue;
      // Is the point visible from the labelled camera (inside its image, not occluded)?
      const Eigen::Vector3d p_t = in.Backproject(u, v, z);
      const Eigen::Vector3d p_w = (target.world_from_cam * p_t.homogeneous()).head<3>();
      const Eigen::Vector3d p_l = (labelled_from_world * p_w.homogeneous()).head<3>();
      if (p_l.z() <= 0) continue;
      const Eigen::Vector2d q = labelled.intrinsics.Project(p_l);
      if (!(q.x() >= -0.5 && q.y() >= -0.5 && q.x() < in.width - 0.5 && q.y() < in.height - 0.5)) {
        continue;
      }
      int surface;
      const double dist = (p_w - eye_l).norm();
      const double hit = RaycastSynthetic(F().scene, eye_l, (p_w - eye_l) / dist, &surface);
      if (std::abs(hit - dist) < 1e-4) {
        ++a.both_visible;
        a.both_visible_ignored += s == kLabelIgnore;
      } else {
        ++a.occluded;
        if (s == kLabelIgnore) {
          ++a.occluded_ignored;
        } else if (s != target.labels.suction.at(u, v)) {
          ++a.occluded_wrong;
        }
      }
    }
  }
  return a;
}

struct TargetPose {
  double azimuth_deg, elevation_deg, radius_m, roll_deg;
};
const TargetPose kTargets[] = {{25, 50, 0.7, 0},
                               {-30, 60, 0.65, 10},
                               {50, 40, 0.75, -5},
                               {-60, 45, 0.7, 0},
                               {10, 70, 0.6, 20}};

TEST(Propagate, ToleranceModel) {
  PropagationOptions o;
  EXPECT_NEAR(o.Tau(1.0), 0.0055 + 0.0005 + 0.003, 1e-12);
  EXPECT_NEAR(o.Tau(2.0), 0.0055 * 4 + 0.001 + 0.003, 1e-12);
  EXPECT_DOUBLE_EQ(o.Tau(0.1), 0.005);  // the 5 mm floor
}

TEST(Propagate, IdentityReproducesTheLabel) {
  const SyntheticView& l = Labelled();
  const PropagationResult res =
      PropagateLabels(View(l), l.labels, View(l), Eigen::Matrix4d::Identity(), {});
  for (size_t i = 0; i < l.depth_m.data.size(); ++i) {
    if (l.depth_m.data[i] > 0) {
      ASSERT_EQ(res.labels.suction.data[i], l.labels.suction.data[i]) << i;
      ASSERT_EQ(res.labels.finger_angles.data[i], l.labels.finger_angles.data[i]) << i;
    } else {
      ASSERT_EQ(res.labels.suction.data[i], kLabelIgnore);
    }
  }
  EXPECT_EQ(res.stats.occluded, 0);
  EXPECT_EQ(res.stats.agreed, res.stats.compared);
}

TEST(Propagate, ExactPosesMatchGroundTruth) {
  const SyntheticView& l = Labelled();
  for (const TargetPose& tp : kTargets) {
    const SyntheticView t = F().Render(LookAt(Eye(tp.azimuth_deg, tp.elevation_deg, tp.radius_m),
                                              kLookAt, tp.roll_deg * kPi / 180));
    const PropagationResult res =
        PropagateLabels(View(l), l.labels, View(t), LabelledFromTarget(l, t.world_from_cam), {});
    const Agreement a = Compare(l, t, res);
    std::printf(
        "azimuth %+.0f deg: agreement %.3f %% of %lld labelled, %.3f %% of %lld pixels "
        "seen by both ignored, %lld occluded\n",
        tp.azimuth_deg, 100 * a.correct_share(), static_cast<long long>(a.non_ignored),
        100 * a.ignored_share(), static_cast<long long>(a.both_visible),
        static_cast<long long>(a.occluded));
    EXPECT_GT(a.both_visible, 100000);
    // Measured 99.86-99.93 % correct and 0.01-0.87 % ignored over the five poses (exact
    // poses and depth; the rest are silhouette pixels that round to the other side).
    EXPECT_GE(a.correct_share(), 0.995) << "azimuth " << tp.azimuth_deg;
    EXPECT_LE(a.ignored_share(), 0.01) << "azimuth " << tp.azimuth_deg;
  }
}

TEST(Propagate, OccludedRegionsAreIgnoredNotWrong) {
  const SyntheticView& l = Labelled();
  // Seen from the far side and low: much of what it sees is hidden behind boxes from the
  // labelled camera.
  const SyntheticView t = F().Render(LookAt(Eye(160, 30, 0.7), kLookAt));
  // Default normals (step spans tau: for noisy sensors), and one-pixel normals (exact depth).
  PropagationOptions exact;
  exact.normal_step_px = 1;
  double default_wrong = -1.0;  // occluded pixels labelled wrong with the default options
  for (const PropagationOptions& o : {PropagationOptions{}, exact}) {
    const PropagationResult res =
        PropagateLabels(View(l), l.labels, View(t), LabelledFromTarget(l, t.world_from_cam), o);
    const Agreement a = Compare(l, t, res);
    const double wrong = double(a.occluded_wrong) / a.occluded;
    if (default_wrong < 0) default_wrong = wrong;
    std::printf(
        "normal step %d px: occluded %lld px: %.2f %% ignored, %.2f %% wrong; reported "
        "occluded %lld\n",
        o.normal_step_px, static_cast<long long>(a.occluded),
        100.0 * a.occluded_ignored / a.occluded, 100 * wrong,
        static_cast<long long>(res.stats.occluded));
    ASSERT_GT(a.occluded, 5000);
    // The rest are occluded points whose nearest labelled neighbour lies on the same surface
    // within tau (e.g. floor just past a silhouette): labelled, and correctly. The wrong ones
    // lie within tau of a box edge (hidden side face vs visible top).
    EXPECT_GE(double(a.occluded_ignored) / a.occluded, 0.95);
    EXPECT_LE(wrong, o.normal_step_px == 1 ? 0.01 : 0.03);
    EXPECT_GE(a.correct_share(), 0.995);
    EXPECT_GT(res.stats.occluded, a.occluded / 2);
  }
  // Without the normal test, the band within tau of box edges comes out wrong.
  PropagationOptions no_normals;
  no_normals.max_normal_angle_deg = 0;
  const Agreement a = Compare(l, t,
                              PropagateLabels(View(l), l.labels, View(t),
                                              LabelledFromTarget(l, t.world_from_cam), no_normals));
  const double no_normal_wrong = double(a.occluded_wrong) / a.occluded;
  std::printf("no normal test: %.2f %% of occluded wrong\n", 100.0 * no_normal_wrong);
  // Measured: 3.44 % without the normal test vs 2.14 % with it (1.6x) on this scene; the test
  // must remove at least a quarter of the wrong pixels, or it has stopped working.
  EXPECT_GT(no_normal_wrong, 1.3 * default_wrong);
}

TEST(Propagate, RotateAngleBitsUnderPureRoll) {
  const CameraIntrinsics in = SyntheticIntrinsics();
  for (double roll_deg : {30.0, -30.0, 45.0, 90.0}) {
    Eigen::Matrix4d labelled_from_target = Eigen::Matrix4d::Identity();
    labelled_from_target.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(roll_deg * kPi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix4d target_from_labelled = InverseRigid(labelled_from_target);
    const int shift = static_cast<int>(std::lround(roll_deg / 15));
    for (int k = 0; k < kNumAngleBins; ++k) {
      const std::vector<Eigen::Vector3d> normals{Eigen::Vector3d(0, 0, -1),
                                                 Eigen::Vector3d(0.3, -0.2, -0.9).normalized(),
                                                 Eigen::Vector3d::Zero()};
      for (const Eigen::Vector3d& n : normals) {
        const double u = 200, v = 300, z = 0.8;
        const Eigen::Vector3d p = in.Backproject(u, v, z);
        const uint16_t out = RotateAngleBits(1u << k, in, u, v, p, n, in, target_from_labelled);
        const int want = ((k - shift) % kNumAngleBins + kNumAngleBins) % kNumAngleBins;
        EXPECT_EQ(out, 1u << want) << "roll " << roll_deg << " bin " << k;
      }
    }
  }
}

TEST(Propagate, CameraRollShiftsAngleBitsByTwo) {
  const SyntheticView& l = Labelled();
  const Eigen::Matrix4d world_from_target = LookAt(Eye(0, 55, 0.7), kLookAt, 30 * kPi / 180);
  const SyntheticView t = F().Render(world_from_target);
  const Eigen::Matrix4d labelled_from_target = LabelledFromTarget(l, world_from_target);
  const PropagationResult res =
      PropagateLabels(View(l), l.labels, View(t), labelled_from_target, {});
  int64_t with_bits = 0, equal_gt = 0, shifted = 0;
  for (int v = 0; v < t.intrinsics.height; ++v) {
    for (int u = 0; u < t.intrinsics.width; ++u) {
      const uint16_t bits = res.labels.finger_angles.at(u, v);
      if (bits == 0) continue;
      ++with_bits;
      equal_gt += bits == t.labels.finger_angles.at(u, v);
      // The labelled pixel this one came from, by the exact pose.
      const Eigen::Vector3d p_l =
          (labelled_from_target * t.intrinsics.Backproject(u, v, t.depth_m.at(u, v)).homogeneous())
              .head<3>();
      const Eigen::Vector2d q = l.intrinsics.Project(p_l);
      const uint16_t src = l.labels.finger_angles.at(static_cast<int>(std::lround(q.x())),
                                                     static_cast<int>(std::lround(q.y())));
      uint16_t want = 0;
      for (int k = 0; k < kNumAngleBins; ++k) {
        if (src & (1u << k)) want |= 1u << ((k + kNumAngleBins - 2) % kNumAngleBins);
      }
      shifted += bits == want;
    }
  }
  std::printf(
      "roll 30 deg: %lld px with angle bits, %.3f %% = ground truth, %.3f %% = source "
      "shifted by -2 bins\n",
      static_cast<long long>(with_bits), 100.0 * equal_gt / with_bits, 100.0 * shifted / with_bits);
  ASSERT_GT(with_bits, 2000);
  // Measured 99.57 % and 99.53 % of 11,749 px; the misses sit on bin borders and silhouettes.
  EXPECT_GE(double(equal_gt) / with_bits, 0.99);
  EXPECT_GE(double(shifted) / with_bits, 0.99);
}

TEST(Propagate, AnglesInGeneralViewsWithinOneBin) {
  const SyntheticView& l = Labelled();
  const SyntheticView t = F().Render(LookAt(Eye(30, 65, 0.7), kLookAt, 0.2));
  const PropagationResult res =
      PropagateLabels(View(l), l.labels, View(t), LabelledFromTarget(l, t.world_from_cam), {});
  int64_t n = 0, exact = 0, near = 0;
  for (size_t i = 0; i < res.labels.finger_angles.data.size(); ++i) {
    const uint16_t got = res.labels.finger_angles.data[i], gt = t.labels.finger_angles.data[i];
    if (got == 0 || gt == 0) continue;
    ++n;
    exact += got == gt;
    const uint16_t widened =
        static_cast<uint16_t>(gt | ((gt << 1) | (gt >> 11)) | ((gt >> 1) | (gt << 11))) & 0xfff;
    near += (got & ~widened) == 0;
  }
  std::printf("general view: %lld px, %.2f %% same bin, %.2f %% within one bin\n",
              static_cast<long long>(n), 100.0 * exact / n, 100.0 * near / n);
  ASSERT_GT(n, 2000);
  // Measured 98.56 % within one bin (60.3 % the same bin): a general view tilts the approach,
  // which turns the projected angle by up to one 15-degree bin.
  EXPECT_GE(double(near) / n, 0.98);
}

TEST(Propagate, MissingDepthIgnoredOrSplatted) {
  const SyntheticView& l = Labelled();
  SyntheticView t = F().Render(LookAt(Eye(20, 50, 0.7), kLookAt));
  SyntheticView truth = t;
  // A hole in the target's depth over boxes and floor.
  int64_t hole = 0;
  for (int v = 150; v < 330; ++v) {
    for (int u = 200; u < 440; ++u) {
      if (t.depth_m.at(u, v) > 0) ++hole;
      t.depth_m.at(u, v) = 0;
    }
  }
  const Eigen::Matrix4d lt = LabelledFromTarget(l, t.world_from_cam);
  PropagationOptions ignore;
  const PropagationResult a = PropagateLabels(View(l), l.labels, View(t), lt, ignore);
  for (int v = 150; v < 330; ++v) {
    for (int u = 200; u < 440; ++u) ASSERT_EQ(a.labels.suction.at(u, v), kLabelIgnore);
  }
  EXPECT_GE(a.stats.no_depth, hole);
  PropagationOptions splat;
  splat.splat_missing_depth = true;
  const PropagationResult b = PropagateLabels(View(l), l.labels, View(t), lt, splat);
  int64_t filled = 0, correct = 0;
  for (int v = 150; v < 330; ++v) {
    for (int u = 200; u < 440; ++u) {
      const uint8_t s = b.labels.suction.at(u, v);
      if (s == kLabelIgnore) continue;
      ++filled;
      correct += s == truth.labels.suction.at(u, v);
    }
  }
  std::printf("splat: filled %.1f %% of the hole, %.2f %% correct\n", 100.0 * filled / hole,
              100.0 * correct / filled);
  int64_t splatted = 0;
  for (uint8_t f : b.fate.data) splatted += f == static_cast<uint8_t>(PixelFate::kSplatted);
  EXPECT_EQ(b.stats.splatted, splatted);
  EXPECT_GE(splatted, filled);
  // Measured 87.6 % of the hole filled, 98.82 % of it correct (wrong only at label borders).
  EXPECT_GE(double(filled) / hole, 0.7);
  EXPECT_GE(double(correct) / filled, 0.98);
}

// The acceptance check's depth test alone gives PropagateLabels' compared / agreed, with and
// without the 2x2 search, at a wrong pose and with missing depth.
TEST(Propagate, DepthAgreementCountsMatchPropagation) {
  const SyntheticView& l = Labelled();
  const SyntheticView t = F().Render(LookAt(Eye(20, 50, 0.75), kLookAt));
  Raster<float> holes = t.depth_m;
  for (int v = 0; v < holes.height; ++v) {
    for (int u = 0; u < holes.width; ++u) {
      if (v % 3 == 0 || u % 4 == 0) holes.at(u, v) = 0;
    }
  }
  const Eigen::Matrix4d truth = LabelledFromTarget(l, t.world_from_cam);
  Eigen::Matrix4d off = Eigen::Matrix4d::Identity();  // 1.5 deg, 10 mm
  off.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(1.5 * kPi / 180, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  off.topRightCorner<3, 1>() = Eigen::Vector3d(0.006, -0.008, 0.0);
  for (const Raster<float>* d : std::vector<const Raster<float>*>{&t.depth_m, &holes}) {
    for (const Eigen::Matrix4d& pose : {truth, Eigen::Matrix4d(truth * off)}) {
      for (bool search : {true, false}) {
        PropagationOptions o;
        o.search_2x2 = search;
        const DepthAgreementCounts c = CountDepthAgreement(View(l), {t.intrinsics, d}, pose, o);
        o.max_normal_angle_deg = 0;
        const PropagationStats s =
            PropagateLabels(View(l), LabelSet{}, {t.intrinsics, d}, pose, o).stats;
        EXPECT_GT(c.compared, 10000);
        EXPECT_EQ(c.compared, s.compared);
        EXPECT_EQ(c.agreed, s.agreed);
      }
    }
  }
}

TEST(Propagate, IcpRestoresAgreementUnderPoseNoise) {
  const SyntheticView& l = Labelled();
  RandomStream rng(7, 0, "reproject pose noise");
  int improved = 0;
  for (const TargetPose& tp : {kTargets[0], kTargets[1], kTargets[3]}) {
    const SyntheticView t = F().Render(LookAt(Eye(tp.azimuth_deg, tp.elevation_deg, tp.radius_m),
                                              kLookAt, tp.roll_deg * kPi / 180));
    // 0.5 deg about a random axis and 3 mm along a random direction.
    Eigen::Vector3d axis(rng.Normal(), rng.Normal(), rng.Normal()),
        dir(rng.Normal(), rng.Normal(), rng.Normal());
    Eigen::Matrix4d noise = Eigen::Matrix4d::Identity();
    noise.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.5 * kPi / 180, axis.normalized()).toRotationMatrix();
    noise.topRightCorner<3, 1>() = 0.003 * dir.normalized();
    const Eigen::Matrix4d noisy_world_from_target = t.world_from_cam * noise;
    const Eigen::Matrix4d given = LabelledFromTarget(l, noisy_world_from_target);
    const PropagationResult before = PropagateLabels(View(l), l.labels, View(t), given, {});
    const IcpResult icp = RefinePose(View(l), View(t), given, {});
    const PropagationResult after =
        PropagateLabels(View(l), l.labels, View(t), icp.labelled_from_target, {});
    const Agreement a0 = Compare(l, t, before), a1 = Compare(l, t, after);
    std::printf(
        "azimuth %+.0f deg: noisy pose %.2f %% agreement (%.2f %% depth), after ICP "
        "%.2f %% (%.2f %% depth); correction %.2f mm %.3f deg, %s\n",
        tp.azimuth_deg, 100 * a0.correct_share(),
        100.0 * before.stats.agreed / before.stats.compared, 100 * a1.correct_share(),
        100.0 * after.stats.agreed / after.stats.compared, icp.correction_m * 1000,
        icp.correction_deg, icp.accepted ? "accepted" : icp.message.c_str());
    EXPECT_TRUE(icp.accepted) << icp.message;
    // Measured 99.90-99.93 % correct after ICP over the three poses (99.86 % or more with
    // the exact pose, the ExactPosesMatchGroundTruth figures).
    EXPECT_GE(a1.correct_share(), 0.99);
    EXPECT_LE(a1.ignored_share(), 0.02);
    improved += a1.correct_share() > a0.correct_share();
  }
  EXPECT_GE(improved, 2);
}

TEST(Propagate, IcpRejectsCorrectionsBeyondTheBound) {
  const SyntheticView& l = Labelled();
  const SyntheticView t = F().Render(LookAt(Eye(25, 50, 0.7), kLookAt));
  Eigen::Matrix4d noise = Eigen::Matrix4d::Identity();
  noise.topRightCorner<3, 1>() = Eigen::Vector3d(0.006, -0.004, 0.003);
  const Eigen::Matrix4d given = LabelledFromTarget(l, t.world_from_cam * noise);
  IcpOptions tight;
  tight.max_correction_m = 0.002;  // the true correction is ~7.8 mm
  const IcpResult r = RefinePose(View(l), View(t), given, tight);
  EXPECT_TRUE(r.converged);
  EXPECT_FALSE(r.accepted);
  EXPECT_GT(r.correction_m, 0.005);  // the offset applied is 7.8 mm, not the 2 mm bound
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ(r.labelled_from_target, given);
}

}  // namespace
}  // namespace bingrasp
