// Physics options and the drop-and-settle simulation of one scene (Bullet, single-threaded).
#include "gen/physics.h"

#include <btBulletDynamicsCommon.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "formats/error.h"
#include "formats/options.h"
#include "formats/random.h"

namespace bingrasp {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
}  // namespace

// --- Options -----------------------------------------------------------------------------

void BinOptions::Declare(OptionTable* t) {
  t->AddRange("inner_size_x_m", &inner_size_x_min_m, &inner_size_x_max_m,
              "inner length, uniform per scene")
      .Range(0.05, 5.0);
  t->AddRange("inner_size_y_m", &inner_size_y_min_m, &inner_size_y_max_m, "inner width")
      .Range(0.05, 5.0);
  t->AddRange("wall_height_m", &wall_height_min_m, &wall_height_max_m, "inner floor to wall top")
      .Range(0.01, 5.0);
  t->Add("wall_thickness_m", &wall_thickness_m, "walls and floor").Range(0.002, 0.5);
  t->Add("position_jitter_m", &position_jitter_m,
         "bin centre offset from the world origin, uniform in [-j, j] in x and y")
      .Range(0.0, 1.0);
  t->AddDegrees("yaw_jitter_deg", &yaw_jitter_rad, "bin rotation about z, uniform in [-j, j]")
      .Range(0.0, 180.0);
  t->Add("friction", &friction, "Coulomb coefficient of the bin and table").Range(0.0, 5.0);
  t->Add("restitution", &restitution, "bin and table restitution").Range(0.0, 1.0);
}

BinOptions BinOptions::FromConfig(const ConfigMap& config) {
  return ReadOptions<BinOptions>(config);
}
void BinOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void BinOptions::Check() const { CheckOptions(*this, "bin"); }

void ObjectSamplingOptions::Declare(OptionTable* t) {
  t->AddRange("count", &count_min, &count_max,
              "objects per scene, uniform; drawn from the manifest by weight")
      .Range(0, 1000);
  t->AddRange("scale_jitter", &scale_jitter_min, &scale_jitter_max,
              "size multiplier on the mesh's unit (mass follows its cube)")
      .Range(0.1, 10.0);
  // [0, 0] would make bins without objects: nothing to label.
  t->Rule(
      "count", [this] { return count_max >= 1; },
      "expected at least one object per scene (hi >= 1)");
}

ObjectSamplingOptions ObjectSamplingOptions::FromConfig(const ConfigMap& config) {
  return ReadOptions<ObjectSamplingOptions>(config);
}
void ObjectSamplingOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void ObjectSamplingOptions::Check() const { CheckOptions(*this, "objects"); }

void PhysicsOptions::Declare(OptionTable* t) {
  t->Add("step_hz", &step_hz, "simulation steps per simulated second").Range(30.0, 10000.0);
  t->Add("max_sim_time_s", &max_sim_time_s, "cap on simulated time of one scene")
      .Range(0.01, 600.0);
  t->Add("settle_linear_speed_m_s", &settle_linear_speed_m_s,
         "settled: every object slower than this ...")
      .Range(1e-6, 10.0);
  t->Add("settle_angular_speed_rad_s", &settle_angular_speed_rad_s, "... and turning slower ...")
      .Range(1e-6, 100.0);
  t->Add("settle_duration_s", &settle_duration_s, "... for this long").Range(0.0, 60.0);
  t->Add("settle_still_m", &settle_still_m,
         "or: no surface point moving more than this over settle_duration_s (0 = off)")
      .Range(0.0, 0.1);
  t->Add("static_check_s", &static_check_s,
         "... and still for this long with the extra damping off, nothing asleep")
      .Range(0.0, 60.0);
  t->Add("static_tolerance_m", &static_tolerance_m,
         "... no surface point moving more than this during that check")
      .Range(1e-6, 1.0);
  t->Add("flat_rolling_friction", &flat_rolling_friction,
         "rolling friction lever arm (m) of flat-sided objects (boxes)")
      .Range(0.0, 1.0);
  t->Refuse("static_rolling_friction",
            "replaced by flat_rolling_friction (the static check keeps each object's own "
            "rolling friction)");
  t->Add("mesh_separation_m", &mesh_separation_m,
         "render meshes moved apart until no overlap or float exceeds this (0 = off)")
      .Range(0.0, 0.01);
  t->Add("settle_mesh_tolerance_m", &settle_mesh_tolerance_m,
         "settled: render-mesh overlap and float at most this (0 = not a criterion)")
      .Range(0.0, 0.1);
  t->Add("spawn_clearance_m", &spawn_clearance_m, "gap below each spawn wave").Range(0.0, 1.0);
  t->Add("wave_size", &wave_size, "objects dropped together").Range(1, 1000);
  t->Add("wave_interval_s", &wave_interval_s, "simulated time between waves").Range(0.0, 60.0);
  t->Add("solver_iterations", &solver_iterations, "sequential impulse iterations per step")
      .Range(1, 1000);
  t->Add("collision_margin_m", &collision_margin_m,
         "Bullet contact margin; hulls are shrunk by it so surfaces stay exact")
      .Range(1e-4, 0.02);
  t->Add("linear_damping", &linear_damping, "velocity damping, 1/s").Range(0.0, 1.0);
  t->Add("angular_damping", &angular_damping, "angular velocity damping, 1/s").Range(0.0, 1.0);
  t->Add("rolling_friction", &rolling_friction,
         "lever arm (m) of rolling resistance of objects that can roll")
      .Range(0.0, 1.0);
  t->Add("flat_sided_box_fill", &flat_sided_box_fill,
         "proxies filling this much of their principal box roll with flat_rolling_friction")
      .Range(0.0, 1.01);
  t->Add("sleep_after_s", &sleep_after_s, "a body calm this long sleeps until something hits it")
      .Range(0.0, 60.0);
  t->Add("inertia_scale", &inertia_scale, "inertia multiplier: steadies small light objects")
      .Range(1.0, 100.0);
  t->Add("min_sim_mass_kg", &min_sim_mass_kg,
         "lighter objects are simulated with this mass (scenes record their own)")
      .Range(0.0, 100.0);
  t->Add("settle_damping_after_s", &settle_damping_after_s,
         "after the last wave has fallen this long ...")
      .Range(0.0, 600.0);
  t->Add("settle_linear_damping", &settle_linear_damping,
         "... damping (1/s) rises to these, draining a pile's creep")
      .Range(0.0, 1.0);
  t->Add("settle_angular_damping", &settle_angular_damping, "(1/s)").Range(0.0, 1.0);
  t->Add("gravity_m_s2", &gravity_m_s2, "gravity").Range(0.1, 100.0);
  t->Add("hull_max_vertices", &hull_max_vertices, "at most this many vertices per convex hull ...")
      .Range(8, 1024);
  t->Add("hull_tolerance_m", &hull_tolerance_m,
         "... and the fewest that leave the mesh at most this outside the simulated surface")
      .Range(0.0, 0.1);
  t->Add("concave_volume_ratio", &concave_volume_ratio, "mesh volume / hull volume below this ...")
      .Range(0.0, 1.0);
  t->Add("concave_min_missing_volume_m3", &concave_min_missing_volume_m3,
         "... and cavities at least this large ...")
      .Range(0.0, 1.0);
  t->Add("concave_min_gap_m", &concave_min_gap_m,
         "... or the hull this far off the mesh somewhere: convex decomposition")
      .Range(0.0, 10.0);
  t->Add("decomposition_max_parts", &decomposition_max_parts, "convex parts per decomposed object")
      .Range(1, 64);
  t->Add("decomposition_cavity_parts", &decomposition_cavity_parts,
         "then parts filling concave_min_gap_m of a cavity are cut, up to this many in all")
      .Range(0, 64);
  t->Add("decomposition_max_triangles", &decomposition_max_triangles,
         "mesh simplified to about this before HACD")
      .Range(100, 1000000);
  // The cache only makes runs faster, never different: the resolved folder is not recorded
  // so that the same seed gives the same bytes on every machine.
  t->Add("cache_dir", &cache_dir,
         "collision cache; \"\" = $BINGRASP_CACHE_DIR, $XDG_CACHE_HOME/bingrasp or "
         "~/.cache/bingrasp")
      .RunLevel();  // where the cache lives is run-level: never in outputs
}

PhysicsOptions PhysicsOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<PhysicsOptions>(c);
}
void PhysicsOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void PhysicsOptions::Check() const { CheckOptions(*this, "physics"); }

std::string PhysicsOptions::ResolvedCacheDir() const {
  if (!cache_dir.empty()) return cache_dir;
  if (const char* env = std::getenv("BINGRASP_CACHE_DIR"); env && *env) return env;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
    return std::string(xdg) + "/bingrasp";
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return std::string(home) + "/.cache/bingrasp";
  }
  return "/tmp/bingrasp-cache";
}

// --- Simulation --------------------------------------------------------------------------

namespace {

// Bullet's length unit is the centimetre: lengths, speeds and rolling-friction levers are
// scaled by kBtPerM on the way in and back on the way out; masses stay in kg. Debian's
// Bullet is single precision, and its GJK stops on absolute tolerances sized for objects
// about one unit across: in metres, the distance it reported between a point and a 64-vertex
// hull of a 6 x 18 cm object was up to 18 mm off (resting proxies interpenetrated 2-5 mm
// while their contacts read 0 mm); in centimetres at most 0.01 mm.
constexpr double kBtPerM = 100.0;

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
// A point or length vector in metres, in Bullet units.
btVector3 MetresToBt(const Eigen::Vector3d& v_m) { return ToBt(v_m * kBtPerM); }
// Bullet units (lengths, speeds) back to metres.
double BtToMetres(btScalar x) { return static_cast<double>(x) / kBtPerM; }
Eigen::Vector3d BtToMetres(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z()) / kBtPerM;
}

// A Bullet pose with its translation in metres.
Eigen::Matrix4d FromBt(const btTransform& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const btMatrix3x3& b = t.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = b[r][c];
  }
  m.topRightCorner<3, 1>() = BtToMetres(t.getOrigin());
  return m;
}

// A pose with its translation in metres, as a Bullet pose.
btTransform PoseToBt(const Eigen::Matrix4d& m) {
  btMatrix3x3 basis(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1),
                    m(2, 2));
  return btTransform(basis, MetresToBt(m.topRightCorner<3, 1>()));
}

Eigen::Matrix4d InverseRigid(const Eigen::Matrix4d& m) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = m.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -inv.topLeftCorner<3, 3>() * m.topRightCorner<3, 1>();
  return inv;
}

// Uniform rotation (Shoemake's uniform quaternion).
btQuaternion UniformRotation(RandomStream* rng) {
  double u1 = rng->Uniform01(), u2 = rng->Uniform01(), u3 = rng->Uniform01();
  double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return btQuaternion(a * std::sin(2 * kPi * u2), a * std::cos(2 * kPi * u2),
                      b * std::sin(2 * kPi * u3), b * std::cos(2 * kPi * u3));
}

struct Body {
  int asset = 0;
  double scale = 1.0;  // jitter on top of the asset mesh (metres)
  double mass_kg = 0.0;
  double radius_m = 0.0;
  std::unique_ptr<btCollisionShape> shape;
  std::vector<std::unique_ptr<btCollisionShape>> children;
  std::unique_ptr<btRigidBody> body;
  bool in_world = false;
  bool removed = false;
};

// One scene's Bullet world; everything it allocates is freed with it.
class World {
 public:
  explicit World(const PhysicsOptions& o)
      : dispatcher_(&config_), world_(&dispatcher_, &broadphase_, &solver_, &config_) {
    world_.setGravity(btVector3(0, 0, -o.gravity_m_s2 * kBtPerM));
    // Bullet's default: no bounce below 0.2 m/s.
    world_.getSolverInfo().m_restitutionVelocityThreshold = 0.2 * kBtPerM;
    world_.getSolverInfo().m_numIterations = o.solver_iterations;
    // Two friction directions with cached directions: without them piles creep for seconds.
    world_.getSolverInfo().m_solverMode |=
        SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;
    // Penetration is pushed out by split impulses at every depth (Bullet's default only
    // beyond 40 mm), so resolving it adds no velocity: the Baumgarte push of shallow contacts
    // kept piles jittering (20 objects, 12 scenes, calm within 8 s: YCB 83 % at 2.8 s per
    // scene, samples 100 % at 0.9 s; Bullet's default erp2 0.2: YCB 83 % at 4.3 s).
    world_.getSolverInfo().m_splitImpulsePenetrationThreshold = 1.0;
    world_.getSolverInfo().m_erp2 = 0.8;
  }
  ~World() {
    for (auto& b : static_bodies_) world_.removeRigidBody(b.get());
  }
  btDiscreteDynamicsWorld& world() { return world_; }
  btRigidBody* AddStatic(std::unique_ptr<btCollisionShape> shape, const btTransform& pose,
                         double friction, double restitution) {
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape.get());
    info.m_startWorldTransform = pose;
    // Bullet multiplies the two bodies' coefficients: square roots make that the geometric
    // mean, so two objects of friction 0.5 slide at 0.5, not at 0.25.
    info.m_friction = std::sqrt(friction);
    info.m_restitution = std::sqrt(restitution);
    static_bodies_.push_back(std::make_unique<btRigidBody>(info));
    static_shapes_.push_back(std::move(shape));
    world_.addRigidBody(static_bodies_.back().get());
    return static_bodies_.back().get();
  }

 private:
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  btDiscreteDynamicsWorld world_;
  std::vector<std::unique_ptr<btCollisionShape>> static_shapes_;
  std::vector<std::unique_ptr<btRigidBody>> static_bodies_;
};

// Bullet shapes of one body: each part's hull in the body frame with its margin, all scaled.
void MakeShape(const CollisionModel& model, double scale, Body* body) {
  const Eigen::Matrix4d& object_from_body = model.object_from_body;
  Eigen::Matrix3d axes_t = object_from_body.topLeftCorner<3, 3>().transpose();
  Eigen::Vector3d com = object_from_body.topRightCorner<3, 1>();
  auto hull_of = [&](size_t p) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (const auto& v : model.parts_in_object_m[p]) {
      Eigen::Vector3d p_in_body = axes_t * (v.cast<double>() - com) * scale;
      hull->addPoint(MetresToBt(p_in_body), false);
    }
    hull->recalcLocalAabb();
    hull->setMargin(model.part_margin_m[p] * scale * kBtPerM);
    return hull;
  };
  if (model.parts_in_object_m.size() == 1) {
    body->shape = hull_of(0);
    return;
  }
  auto compound =
      std::make_unique<btCompoundShape>(true, static_cast<int>(model.parts_in_object_m.size()));
  btTransform identity;
  identity.setIdentity();
  double margin_m = 0.0;
  for (size_t p = 0; p < model.parts_in_object_m.size(); ++p) {
    body->children.push_back(hull_of(p));
    compound->addChildShape(identity, body->children.back().get());
    margin_m = std::max(margin_m, model.part_margin_m[p]);
  }
  compound->setMargin(margin_m * scale * kBtPerM);
  body->shape = std::move(compound);
}

// The first draw of a scene's "objects" stream.
int DrawObjectCount(const ObjectSamplingOptions& object_options, RandomStream* object_rng) {
  return static_cast<int>(
      object_rng->UniformInt(object_options.count_min, object_options.count_max));
}

}  // namespace

int SceneObjectCount(const ObjectSamplingOptions& object_options, uint64_t seed,
                     int64_t scene_index) {
  RandomStream object_rng(seed, scene_index, "objects");
  return DrawObjectCount(object_options, &object_rng);
}

SettledScene SimulateScene(const AssetLibrary& assets, const CollisionLibrary& collision,
                           const BinOptions& bin_options,
                           const ObjectSamplingOptions& object_options, const PhysicsOptions& po,
                           uint64_t seed, int64_t scene_index,
                           const std::vector<Eigen::Matrix4d>* start_world_from_object) {
  if (assets.assets.empty()) throw InputError("the object manifest has no objects");
  if (collision.models.size() != assets.assets.size()) {
    throw WorkError("collision library does not match the asset library");
  }
  SettledScene out;

  // The bin.
  RandomStream bin_rng(seed, scene_index, "bin");
  BinRecord& bin = out.bin;
  const double t = bin_options.wall_thickness_m;
  bin.inner_size_m.x() =
      bin_rng.Uniform(bin_options.inner_size_x_min_m, bin_options.inner_size_x_max_m);
  bin.inner_size_m.y() =
      bin_rng.Uniform(bin_options.inner_size_y_min_m, bin_options.inner_size_y_max_m);
  bin.inner_size_m.z() =
      bin_rng.Uniform(bin_options.wall_height_min_m, bin_options.wall_height_max_m);
  bin.wall_thickness_m = t;
  const double jx = bin_rng.Uniform(-1, 1) * bin_options.position_jitter_m;
  const double jy = bin_rng.Uniform(-1, 1) * bin_options.position_jitter_m;
  const double yaw = bin_rng.Uniform(-1, 1) * bin_options.yaw_jitter_rad;
  bin.world_from_bin.setIdentity();
  bin.world_from_bin(0, 0) = std::cos(yaw);
  bin.world_from_bin(0, 1) = -std::sin(yaw);
  bin.world_from_bin(1, 0) = std::sin(yaw);
  bin.world_from_bin(1, 1) = std::cos(yaw);
  bin.world_from_bin(0, 3) = jx;
  bin.world_from_bin(1, 3) = jy;
  out.table_z_m = -t;
  const double hx = bin.inner_size_m.x() / 2, hy = bin.inner_size_m.y() / 2;
  const double wall_h = bin.inner_size_m.z();
  const Eigen::Matrix4d bin_from_world = InverseRigid(bin.world_from_bin);

  std::vector<Body> bodies;  // outlives the world, which refers to the bodies until it dies
  auto ScaledObjectFromBody = [&](const Body& b) {
    Eigen::Matrix4d object_from_body = collision.models[b.asset].object_from_body;
    object_from_body.topRightCorner<3, 1>() *= b.scale;
    return object_from_body;
  };
  World world(po);
  auto add_box = [&](const Eigen::Vector3d& size_m, const Eigen::Vector3d& centre_in_bin) {
    auto box = std::make_unique<btBoxShape>(MetresToBt(size_m / 2));
    box->setMargin(std::min(po.collision_margin_m, 0.25 * size_m.minCoeff()) * kBtPerM);
    Eigen::Matrix4d bin_from_box = Eigen::Matrix4d::Identity();
    bin_from_box.topRightCorner<3, 1>() = centre_in_bin;
    return world.AddStatic(std::move(box), PoseToBt(bin.world_from_bin * bin_from_box),
                           bin_options.friction, bin_options.restitution);
  };
  // The floor's collision box reaches well into the (static) table, so the pile cannot
  // press a thin object through a thin floor.
  const double floor_m = std::max(t, 0.05);
  add_box({2 * hx + 2 * t, 2 * hy + 2 * t, floor_m}, {0, 0, -floor_m / 2});
  std::vector<const btCollisionObject*> walls;
  walls.push_back(add_box({t, 2 * hy + 2 * t, wall_h}, {hx + t / 2, 0, wall_h / 2}));
  walls.push_back(add_box({t, 2 * hy + 2 * t, wall_h}, {-hx - t / 2, 0, wall_h / 2}));
  walls.push_back(add_box({2 * hx, t, wall_h}, {0, hy + t / 2, wall_h / 2}));
  walls.push_back(add_box({2 * hx, t, wall_h}, {0, -hy - t / 2, wall_h / 2}));
  {
    btTransform identity;
    identity.setIdentity();
    world.AddStatic(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), -t * kBtPerM),
                    identity, bin_options.friction, bin_options.restitution);
  }

  // The objects: count, assets by weight, scale jitter.
  RandomStream object_rng(seed, scene_index, "objects");
  int count = DrawObjectCount(object_options, &object_rng);
  if (start_world_from_object) count = static_cast<int>(start_world_from_object->size());
  double total_weight = 0.0;
  for (const auto& a : assets.assets) total_weight += a.spec.weight;
  bodies.resize(count);
  for (int i = 0; i < count; ++i) {
    double u = object_rng.Uniform01() * total_weight;
    int pick = static_cast<int>(assets.assets.size()) - 1;
    for (size_t a = 0; a < assets.assets.size(); ++a) {
      u -= assets.assets[a].spec.weight;
      if (u < 0) {
        pick = static_cast<int>(a);
        break;
      }
    }
    Body& b = bodies[i];
    b.asset = pick;
    b.scale = object_rng.Uniform(object_options.scale_jitter_min, object_options.scale_jitter_max);
    if (object_options.scale_jitter_min == object_options.scale_jitter_max) {
      b.scale = object_options.scale_jitter_min;
    }
    const CollisionModel& model = collision.models[pick];
    b.mass_kg = assets.assets[pick].mass_kg * b.scale * b.scale * b.scale;
    b.radius_m = model.bounding_radius_m * b.scale;
    MakeShape(model, b.scale, &b);
    // Inflated inertia steadies small, light objects (a 20 g bolt rocks for seconds at
    // 240 Hz); resting poses depend on mass and geometry only.
    const double sim_mass_kg = std::max(b.mass_kg, po.min_sim_mass_kg);
    btVector3 inertia =
        ToBt(model.principal_inertia_per_kg *
             (po.inertia_scale * sim_mass_kg * b.scale * b.scale * kBtPerM * kBtPerM));
    btRigidBody::btRigidBodyConstructionInfo info(sim_mass_kg, nullptr, b.shape.get(), inertia);
    info.m_friction = std::sqrt(assets.assets[pick].spec.friction);  // see AddStatic
    info.m_restitution = std::sqrt(assets.assets[pick].spec.restitution);
    // A flat-sided object does not roll: rolling friction would only hold it on an edge or a
    // corner (released later, it stays balanced there).
    const double rolling_m = model.flat_sided
                                 ? std::min(po.rolling_friction, po.flat_rolling_friction)
                                 : po.rolling_friction;
    info.m_rollingFriction = rolling_m * kBtPerM;  // a lever: a length
    info.m_spinningFriction = rolling_m * kBtPerM;
    info.m_linearDamping = po.linear_damping;
    info.m_angularDamping = po.angular_damping;
    info.m_linearSleepingThreshold = po.settle_linear_speed_m_s * kBtPerM;
    info.m_angularSleepingThreshold = po.settle_angular_speed_rad_s;
    b.body = std::make_unique<btRigidBody>(info);
    // Thin objects falling fast would tunnel through a wall in one step without CCD.
    double thin_m = std::max(1e-3, model.min_half_extent_m * b.scale);
    b.body->setCcdMotionThreshold(thin_m * kBtPerM);
    b.body->setCcdSweptSphereRadius(0.5 * thin_m * kBtPerM);
  }

  // Spawning in waves above everything already in the world, so nothing starts overlapping.
  RandomStream spawn_rng(seed, scene_index, "spawn");
  int next_spawn = 0;
  auto spawn_wave = [&]() {
    double base_z = wall_h;
    for (const Body& b : bodies) {
      if (!b.in_world) continue;
      base_z =
          std::max(base_z, BtToMetres(b.body->getWorldTransform().getOrigin().z()) + b.radius_m);
    }
    base_z += po.spawn_clearance_m;
    std::vector<Eigen::Vector4d> placed;  // x, y, z (bin frame), radius
    int end = std::min(count, next_spawn + po.wave_size);
    for (; next_spawn < end; ++next_spawn) {
      Body& b = bodies[next_spawn];
      double r = b.radius_m;
      // The whole bounding sphere over the inner floor: an object overhanging a wall as it
      // lands tips out of the bin.
      double mx = std::max(0.0, hx - r);
      double my = std::max(0.0, hy - r);
      double x = spawn_rng.Uniform(-mx, mx), y = spawn_rng.Uniform(-my, my);
      double z = base_z + r;
      for (bool moved = true; moved;) {
        moved = false;
        for (const auto& s : placed) {
          double dxy = std::hypot(x - s[0], y - s[1]);
          double dz = std::abs(z - s[2]);
          if (dxy < r + s[3] && dz < r + s[3]) {
            z = s[2] + r + s[3] + 1e-4;
            moved = true;
          }
        }
      }
      placed.emplace_back(x, y, z, r);
      Eigen::Vector4d p_in_world = bin.world_from_bin * Eigen::Vector4d(x, y, z, 1);
      btTransform pose(UniformRotation(&spawn_rng), MetresToBt(p_in_world.head<3>()));
      if (start_world_from_object) {
        pose = PoseToBt((*start_world_from_object)[next_spawn] * ScaledObjectFromBody(b));
      }
      b.body->setWorldTransform(pose);
      world.world().addRigidBody(b.body.get());
      b.in_world = true;
    }
  };

  // The next wave waits until the last one is down in the bin (or, in an overflowing bin,
  // has come to rest): spawning above objects still in the air would drop it from ever
  // higher, and objects falling from a metre bounce out of the bin.
  auto spawn_zone_clear = [&]() {
    for (const Body& b : bodies) {
      if (!b.in_world) continue;
      const double z_m = BtToMetres(b.body->getWorldTransform().getOrigin().z());
      if (z_m - b.radius_m > wall_h && BtToMetres(b.body->getLinearVelocity().length()) > 0.1) {
        return false;
      }
    }
    return true;
  };
  const double dt = 1.0 / po.step_hz;
  const int max_steps = static_cast<int>(std::ceil(po.max_sim_time_s * po.step_hz));
  const int calm_needed =
      std::max(1, static_cast<int>(std::ceil(po.settle_duration_s * po.step_hz)));
  int step = 0;
  double next_wave_s = 0.0;
  double damping_clock_s = 0.0;  // the extra damping starts settle_damping_after_s after this
  bool damped = false;
  const int check_needed = static_cast<int>(std::ceil(po.static_check_s * po.step_hz));
  const int release_steps = static_cast<int>(std::ceil(0.1 * po.step_hz));
  int check_start = -1;  // step the undamped static check began, -1 = not checking
  auto set_damping = [&](bool extra) {
    for (Body& b : bodies) {
      if (extra) {
        b.body->setDamping(po.settle_linear_damping, po.settle_angular_damping);
      } else {
        b.body->setDamping(po.linear_damping, po.angular_damping);
      }
    }
    damped = extra;
  };
  // The static check: extra damping off, every body awake (a sleeping body never tips); it
  // passes when nothing moves by more than static_tolerance_m.
  std::vector<btTransform> check_poses(count);
  auto begin_check = [&]() {
    set_damping(false);
    for (int i = 0; i < count; ++i) {
      if (!bodies[i].in_world) continue;
      bodies[i].body->forceActivationState(DISABLE_DEACTIVATION);
      check_poses[i] = bodies[i].body->getWorldTransform();
    }
    check_start = step;
  };
  // Largest displacement of any body's surface since the check began (bounded by the
  // centre's displacement plus the bounding radius times the turn).
  auto moved_since = [&](const std::vector<btTransform>& poses) {
    double worst = 0.0;
    for (int i = 0; i < count; ++i) {
      if (!bodies[i].in_world) continue;
      const btTransform& now = bodies[i].body->getWorldTransform();
      const btTransform& then = poses[i];
      const double shift = BtToMetres((now.getOrigin() - then.getOrigin()).length());
      const double turn = (then.getRotation().inverse() * now.getRotation()).getAngle();
      worst = std::max(worst, shift + bodies[i].radius_m * std::min(turn, 2 * kPi - turn));
    }
    return worst;
  };
  auto end_check = [&]() {
    // Awake again with a fresh sleep clock, or a body would fall asleep mid-fall.
    for (Body& b : bodies) {
      if (!b.in_world) continue;
      b.body->forceActivationState(ACTIVE_TAG);
      b.body->setDeactivationTime(0.0);
    }
    check_start = -1;
  };
  // Steps until every spawned object has been calm for settle_duration_s and then, with the
  // extra damping released, for static_check_s more (or the cap).
  // The still criterion: every body's pose when the current still window began.
  std::vector<btTransform> window_poses(count);
  auto settle = [&](int step_limit) {
    int calm = 0;
    int still = 0;  // steps the still window has lasted (0: it begins at the next step)
    while (step < step_limit) {
      double now_s = step * dt;
      if (next_spawn < count && now_s >= next_wave_s && spawn_zone_clear()) {
        spawn_wave();
        next_wave_s = now_s + po.wave_interval_s;
        damping_clock_s = now_s;
        calm = 0;
        still = 0;
      }
      if (!damped && check_start < 0 && next_spawn >= count &&
          now_s >= damping_clock_s + po.settle_damping_after_s) {
        set_damping(true);
      }
      world.world().stepSimulation(dt, 0, dt);
      ++step;
      // Bullet puts a body to sleep after gDeactivationTime (2 s) below its sleeping
      // thresholds; a global we must not change, so we advance the body's own clock instead.
      for (Body& b : bodies) {
        if (!b.in_world) continue;
        const double calm_s = b.body->getDeactivationTime();
        if (calm_s > po.sleep_after_s && calm_s < gDeactivationTime) {
          b.body->setDeactivationTime(gDeactivationTime + dt);
        }
      }
      bool all_calm = true;
      for (const Body& b : bodies) {
        if (!b.in_world) continue;
        if (BtToMetres(b.body->getLinearVelocity().length()) >= po.settle_linear_speed_m_s ||
            b.body->getAngularVelocity().length() >= po.settle_angular_speed_rad_s) {
          all_calm = false;
          break;
        }
      }
      if (check_start >= 0) {
        // Releasing the damping and waking sleepers gives every contact a small jolt (up
        // to ~1 mm): poses are compared from release_steps on.
        if (step - check_start == release_steps) {
          for (int i = 0; i < count; ++i) {
            if (bodies[i].in_world) check_poses[i] = bodies[i].body->getWorldTransform();
          }
        }
        if (step - check_start > release_steps &&
            moved_since(check_poses) > po.static_tolerance_m) {
          // It moved without the extra damping: it was held, not resting. Let it move
          // freely for another static_check_s (what tips, tips), then damp again.
          end_check();
          damping_clock_s = step * dt - po.settle_damping_after_s + po.static_check_s;
          calm = 0;
          still = 0;
        } else if (step - check_start >= release_steps + check_needed) {
          end_check();
          return true;
        }
        continue;
      }
      calm = all_calm ? calm + 1 : 0;
      // Still: nothing has moved more than settle_still_m since the window began. A body
      // jittering in place (a 6 g sponge between 0.4 kg boxes at 16 mm/s, 0.5 mm net)
      // never passes the speed test, yet its pose is as final as a sleeping body's.
      if (po.settle_still_m > 0.0) {
        if (still == 0) {
          for (int i = 0; i < count; ++i) window_poses[i] = bodies[i].body->getWorldTransform();
          still = 1;
        } else {
          still = moved_since(window_poses) <= po.settle_still_m ? still + 1 : 0;
        }
      }
      if (next_spawn >= count && (calm >= calm_needed || still > calm_needed)) {
        if (check_needed <= 0) return true;
        begin_check();
      }
    }
    if (check_start >= 0) end_check();
    return false;
  };

  auto body_index = [&](const btCollisionObject* o) -> int {
    for (int i = 0; i < count; ++i) {
      if (bodies[i].body.get() == o) return i;
    }
    return -1;
  };
  auto is_wall = [&](const btCollisionObject* o) {
    return std::find(walls.begin(), walls.end(), o) != walls.end();
  };

  bool settled = settle(max_steps);
  int removed = 0;
  for (int round = 0; round < 3; ++round) {
    // Outside the footprint, fallen through, or touching a wall at its top.
    std::vector<bool> remove(count, false);
    for (int i = 0; i < count; ++i) {
      if (!bodies[i].in_world) continue;
      const Eigen::Vector4d c_in_bin =
          bin_from_world * FromBt(bodies[i].body->getWorldTransform()).col(3);
      if (std::abs(c_in_bin.x()) > hx || std::abs(c_in_bin.y()) > hy || c_in_bin.z() < 0) {
        remove[i] = true;
      }
    }
    world.world().performDiscreteCollisionDetection();
    btDispatcher* dispatcher = world.world().getDispatcher();
    for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
      const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
      const btCollisionObject* a = manifold->getBody0();
      const btCollisionObject* b = manifold->getBody1();
      if (!is_wall(a) && !is_wall(b)) continue;
      int i = body_index(is_wall(a) ? b : a);
      if (i < 0) continue;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        const btManifoldPoint& point = manifold->getContactPoint(p);
        if (BtToMetres(point.getDistance()) > 2 * po.collision_margin_m) continue;
        const btVector3& q = is_wall(a) ? point.getPositionWorldOnA() : point.getPositionWorldOnB();
        const Eigen::Vector4d q_in_bin = bin_from_world * BtToMetres(q).homogeneous();
        if (q_in_bin.z() > wall_h - 0.5 * t) remove[i] = true;
      }
    }
    int removed_now = 0;
    for (int i = 0; i < count; ++i) {
      if (!remove[i]) continue;
      world.world().removeRigidBody(bodies[i].body.get());
      bodies[i].in_world = false;
      bodies[i].removed = true;
      ++removed_now;
    }
    removed += removed_now;
    if (removed_now == 0) break;
    // What leaned on a removed object may move: settle again within a fresh cap. (A third
    // of it left 3 of 20 piles of YCB scans at 0.5x and 1.7x their size moving, where 5 of
    // 20 objects overflow the bin; the full cap, none, at +12 % time per scene.)
    settled = settle(step + max_steps);
  }

  for (int i = 0; i < count; ++i) {
    Body& b = bodies[i];
    if (!b.in_world) continue;
    const Asset& asset = assets.assets[b.asset];
    const Eigen::Matrix4d object_from_body = ScaledObjectFromBody(b);
    SceneObject object;
    object.name = asset.spec.name;
    object.mesh_path = asset.spec.mesh_path;
    object.mesh_sha256 = asset.sha256;
    object.material = asset.spec.material;
    object.mass_kg = b.mass_kg;
    object.scale = asset.spec.metres_per_unit * b.scale;
    object.world_from_object = FromBt(b.body->getWorldTransform()) * InverseRigid(object_from_body);
    out.objects.push_back(object);
    out.asset_of_object.push_back(b.asset);
  }
  for (Body& b : bodies) {
    if (b.in_world) world.world().removeRigidBody(b.body.get());
    b.in_world = false;
  }
  // Penetration and gaps on the render meshes, the ones the views show.
  std::vector<PlacedSurface> placed;
  for (size_t i = 0; i < out.objects.size(); ++i) {
    const int asset = out.asset_of_object[i];
    if (asset >= static_cast<int>(collision.surfaces.size()) || !collision.surfaces[asset]) {
      throw WorkError("collision library has no render-mesh queries");
    }
    PlacedSurface p;
    p.surface = collision.surfaces[asset].get();
    const double jitter = out.objects[i].scale / assets.assets[asset].spec.metres_per_unit;
    p.world_from_mesh = out.objects[i].world_from_object;
    p.world_from_mesh.topLeftCorner<3, 3>() *= jitter;
    placed.push_back(p);
  }
  out.contacts = MeasureMeshContacts(placed, bin);
  auto deepest_m = [&]() {
    return std::max(
        {out.contacts.max_overlap_m, out.contacts.max_floor_m, out.contacts.max_wall_m});
  };
  // The render-mesh rest, where something is beyond its tolerance.
  if (po.mesh_separation_m > 0 &&
      std::max(deepest_m(), out.contacts.max_float_m) > po.mesh_separation_m) {
    out.separation = SeparateMeshes(&placed, bin, po.mesh_separation_m);
    for (size_t i = 0; i < out.objects.size(); ++i) {
      out.objects[i].world_from_object.topRightCorner<3, 1>() =
          placed[i].world_from_mesh.topRightCorner<3, 1>();
    }
    out.contacts = MeasureMeshContacts(placed, bin);
  }
  for (size_t i = 0; i < out.objects.size(); ++i) {
    out.objects[i].penetration_m = out.contacts.depth_m[i];
    out.objects[i].float_m = out.contacts.float_m[i];
  }
  const double penetration_m = deepest_m();
  out.static_rest = settled;
  out.physics.settled = settled && (po.settle_mesh_tolerance_m <= 0 ||
                                    (penetration_m <= po.settle_mesh_tolerance_m &&
                                     out.contacts.max_float_m <= po.settle_mesh_tolerance_m));
  out.physics.simulated_time_s = step * dt;
  out.physics.max_penetration_m = penetration_m;
  out.physics.max_float_m = out.contacts.max_float_m;
  out.physics.removed_objects = removed;
  out.physics.spawned_objects = next_spawn;
  out.sim_steps = step;
  return out;
}

}  // namespace bingrasp
