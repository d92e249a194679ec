// Physics of scene generation: a bin on a table, objects dropped into it with Bullet and
// simulated until they rest.
//
// Frames. World: origin at the centre of the *nominal* bin's inner floor, z up (DESIGN.md).
// A scene may jitter the bin's position (x, y) and yaw about z; that jitter is the scene's
// `world_from_bin` (z offset always 0, so the inner floor is at world z = 0 and the table
// top, the bin's underside, at z = -wall_thickness). With zero jitter world_from_bin is the
// identity. Bin frame: origin at the inner floor centre, x/y along the bin's inner sides.
//
// Bodies. Each object's Bullet body sits at its centre of mass with principal axes
// (`object_from_body`); collision geometry is one convex hull (<= hull_max_vertices) or a
// convex decomposition (HACD, <= decomposition_max_parts hulls), each hull shrunk inwards by
// the collision margin so that Bullet's margin-inflated surface matches the mesh. A scene's
// shapes are built from the shared, immutable CollisionLibrary and freed with the scene.
// Inside Bullet lengths are centimetres (its GJK is accurate at that scale, not in metres);
// every option and result here is in metres.
//
// Determinism. One Bullet world per scene, single-threaded, with inputs drawn only from
// RandomStream(seed, scene_index, ...): the same seed and index give bit-identical poses in
// any thread or process.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/assets.h"
#include "formats/config.h"
#include "formats/manifest.h"
#include "formats/scene.h"
#include "gen/mesh_contact.h"
#include "geometry/surface_query.h"

namespace bingrasp {

class OptionTable;

// Config section `bin:`. Sizes are inner sizes; each [lo, hi] range is sampled uniformly per
// scene.
struct BinOptions {
  double inner_size_x_min_m = 0.50;  // metres; config inner_size_x_m: [lo, hi]
  double inner_size_x_max_m = 0.60;  // (a 600 x 400 mm crate's inner size at most)
  double inner_size_y_min_m = 0.35;  // metres; config inner_size_y_m: [lo, hi]
  double inner_size_y_max_m = 0.40;
  double wall_height_min_m = 0.25;  // metres, inner floor to wall top; config wall_height_m
  double wall_height_max_m = 0.25;
  double wall_thickness_m = 0.01;   // metres, walls and floor
  double position_jitter_m = 0.02;  // metres; bin centre uniform in [-j, j] in x and y
  double yaw_jitter_rad = 5.0 * 3.14159265358979323846 / 180.0;  // config yaw_jitter_deg; [-j, j]
  double friction = 0.5;     // Coulomb coefficient of the bin and table
  double restitution = 0.1;  // dimensionless

  void Declare(OptionTable* table);  // the one declaration of every key (physics.cpp)
  static BinOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

// Config section `objects:`.
struct ObjectSamplingOptions {
  int count_min = 5;  // objects per scene, config count: [lo, hi] (uniform)
  int count_max = 25;
  double scale_jitter_min = 1.0;  // uniform size multiplier on top of the mesh unit;
  double scale_jitter_max = 1.0;  // config scale_jitter: [lo, hi]. Mass scales with its cube.

  void Declare(OptionTable* table);
  static ObjectSamplingOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;
};

// Config section `physics:` (simulation and collision shapes).
struct PhysicsOptions {
  double step_hz = 240.0;  // simulation steps per simulated second
  // Cap on simulated time of one scene. Most 20-object piles rest in 2-6 s; the few still
  // collapsing slowly at 8 s (200 scenes of 5-25 YCB scans: 9) calm by 12 s (1 left); with
  // the static check 3 of 60 20-object YCB piles needed more than 12 s (none more than 16).
  double max_sim_time_s = 16.0;
  double settle_linear_speed_m_s = 0.01;    // settled: every object slower than this ...
  double settle_angular_speed_rad_s = 0.1;  // ... and turning slower than this ...
  double settle_duration_s = 0.5;           // ... for this long
  // ... or no surface point (centre shift + bounding radius x turn) moved more than this
  // over settle_duration_s: a light body jittering in place between heavy ones never slows
  // below the speeds, yet stays within a fraction of a millimetre (0 = off).
  double settle_still_m = 0.001;
  // Static-rest check (off when 0): after the calm criterion, still for this long with the
  // extra settle damping released and nothing asleep; after a 0.1 s release transient no
  // surface point may move more than static_tolerance_m, else the objects move on freely,
  // are damped again and re-checked. Each object keeps its own rolling friction: the check
  // removes only what the settle adds (damping, sleep). A box balanced on an edge 0.001 deg
  // off, calm before its tip grows, falls here. 20-object scenes, one core, settled share and
  // time per scene without -> with it: YCB scans 100 -> 100 % (60, 16 s cap), 2.3 -> 3.0 s;
  // samples 97 -> 100 % (30), 1.0 -> 1.1 s; hulls 98 -> 98 % (40), 0.45 -> 0.55 s; all-
  // decomposed procedural objects 100 -> 92 % (12), 2.9 -> 7.1 s. Lowering every object's
  // rolling friction to 0.001 for the check made 15-37 % of YCB piles roll on past the cap.
  double static_check_s = 0.3;
  double static_tolerance_m = 0.001;
  // Rolling friction lever (m) of flat-sided objects (see rolling_friction): a box on an
  // edge with its centre within this of the edge is held there (0.001 held the 43/47 deg
  // box of PhysicsTest.BoxDroppedOnItsEdgeSettlesFlat); a flat face rolls on nothing.
  double flat_rolling_friction = 0.0;
  // Render-mesh rest (gen/mesh_contact.h), off when 0: once Bullet's proxies rest, the
  // render meshes are moved apart / lowered (translations only) until none is deeper than
  // this in anything nor floats more than this. The proxies keep the meshes within
  // hull_tolerance_m of their surface, so what is left to do is mostly lowering objects that
  // rest on a part bridging a cavity (theirs or a neighbour's): 30 20-object YCB piles,
  // max float 2.1 -> 0.46 mm, objects lowered by up to 8.5 mm, +0.1-0.3 s per scene.
  double mesh_separation_m = 0.0005;
  // Settled also means (when > 0): measured on the render meshes, no overlap (objects,
  // floor, walls) and no float beyond this.
  double settle_mesh_tolerance_m = 0.001;
  double spawn_clearance_m = 0.02;  // gap between spawned objects and everything below
  int wave_size = 8;                // objects spawned together
  double wave_interval_s = 0.3;     // simulated time between waves
  int solver_iterations = 30;       // sequential impulse iterations per step
  // Bullet contact margin; hulls are shrunk by it so surfaces stay where the mesh is, and it
  // rounds their edges (a right angle by 0.41x the margin: see hull_tolerance_m). 20-object
  // YCB piles, 30 scenes, with the render-mesh rest: 2 mm leaves meshes up to 3.9 mm outside
  // their proxies; 1 mm 100 % settled at 1.7 s per scene, 0.5 mm 93 % at 2.1 s.
  double collision_margin_m = 0.001;
  double linear_damping = 0.05;  // 1/s, Bullet's velocity damping
  double angular_damping = 0.2;  // 1/s
  // Bullet rolling friction (m), stops endless rolling of round objects. Objects whose proxy
  // fills at least flat_sided_box_fill of its principal box (boxes, not plates: thinnest
  // side >= 0.1x the longest, or they rock for seconds on round neighbours) get
  // flat_rolling_friction instead: 0.01 held 8 of 40 dropped 100 x 70 x 50 mm boxes
  // balanced on an edge or a corner, tilted 20-42 degrees (0 of 40 with 0.001; lowering it
  // only once the box is calm leaves it balanced).
  double rolling_friction = 0.01;
  double flat_sided_box_fill = 0.9;
  double sleep_after_s = 0.3;  // a body calm this long sleeps until something hits it
  double inertia_scale = 2.0;  // inertia multiplier (>= 1) for stable small objects
  // Lighter objects are simulated with this mass (scene files and labels keep their own):
  // Bullet's solver jitters at mass ratios near 100 (a 6 g sponge under 0.4 kg boxes moved
  // 1-2 mm per 0.5 s for the whole 8 s), and a resting pile's shape hardly depends on it.
  // 20-object YCB scenes calm within 8 s: 83 % with 0, 97 % (60 scenes) with 0.3 kg and
  // settle_still_m (100 % with the 12 s cap); simulated time 5.0 -> 3.7 s per scene.
  double min_sim_mass_kg = 0.3;
  // Once the last wave has fallen for settle_damping_after_s, damping rises to these (1/s):
  // it drains the slow creep of a pile without changing where things can rest.
  double settle_damping_after_s = 1.0;
  double settle_linear_damping = 0.9;
  double settle_angular_damping = 0.9;
  double gravity_m_s2 = 9.81;
  // Collision shapes.
  // Vertices per convex hull: the fewest (32, 64, ... up to hull_max_vertices) that leave the
  // mesh at most hull_tolerance_m outside the simulated surface.
  int hull_max_vertices = 512;
  double hull_tolerance_m = 0.0003;
  // auto: decompose when mesh volume / hull volume < concave_volume_ratio and the hull's
  // extra volume (the cavities) is at least concave_min_missing_volume_m3 or the hull stands
  // concave_min_gap_m or more off the mesh somewhere; else one hull. (A half-size mug, 30 ml
  // of cavity, simulated as a hull floated 20 mm on what lay in its mouth.)
  double concave_volume_ratio = 0.8;
  double concave_min_missing_volume_m3 = 5e-5;  // m^3 (50 ml)
  double concave_min_gap_m = 0.01;
  int decomposition_max_parts = 8;  // convex parts per decomposed object (HACD) ...
  // ... then, if this is more, parts that fill concave_min_gap_m or more of a cavity are cut
  // in two, the worst first, up to this many parts in all. A cup's outer wall is one convex
  // patch, and its part the whole cup: what lands in its mouth rests on it, up to the
  // cavity's depth above the mesh (a half-size YCB mug: 20 mm). Off by default (0): 16 keeps
  // cups open (20 scaled-scan piles: 19 settled and float <= 0.44 mm, vs 18 and 20 mm) but
  // on the YCB scans costs 22 % more settle time (1.84 vs 1.51 s per scene, 59 of 60 settled).
  int decomposition_cavity_parts = 0;
  int decomposition_max_triangles = 3000;  // mesh simplified to about this before HACD
  std::string cache_dir;  // "" = $BINGRASP_CACHE_DIR, $XDG_CACHE_HOME/bingrasp, ~/.cache/...

  void Declare(OptionTable* table);
  static PhysicsOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;
  // The cache folder actually used (cache_dir or the environment's).
  std::string ResolvedCacheDir() const;
};

// Collision geometry of one asset, in the object (mesh) frame in metres, scale jitter 1.
struct CollisionModel {
  CollisionShape kind = CollisionShape::kHull;  // kHull or kDecomposition, never kAuto
  // Convex parts: vertices of each hull, already shrunk by its margin, and that margin (m):
  // collision_margin_m, or a half or a quarter of it on parts whose sharp edges the margin
  // would round off by more than hull_tolerance_m.
  std::vector<std::vector<Eigen::Vector3f>> parts_in_object_m;
  std::vector<double> part_margin_m;
  Eigen::Matrix4d object_from_body = Eigen::Matrix4d::Identity();      // COM, principal axes
  Eigen::Vector3d principal_inertia_per_kg = Eigen::Vector3d::Zero();  // m^2 (I / mass)
  double bounding_radius_m = 0.0;  // largest distance of a part vertex from the COM
  double min_half_extent_m = 0.0;  // smallest half side of the parts' box in the body frame
  double volume_ratio = 1.0;       // mesh volume / convex hull volume
  // The proxy's hull fills at least flat_sided_box_fill of its box along the principal axes
  // (1 for a box, pi/4 for a cylinder) and its thinnest side is >= 0.1x its longest.
  bool flat_sided = false;
  bool from_cache = false;  // hull or decomposition read from the disk cache
};

// How far the vertices of `mesh` (the asset's render mesh, object frame) lie outside the
// proxy Bullet simulates (each part's hull grown by its margin): what two resting proxies
// can hide of their meshes' overlap. Exact; about 0.1 s per 16k-triangle scan (benchmarks).
double MeshOutsideProxyM(const CollisionModel& model, const TriangleMesh& mesh);

// Collision models of every asset of a library (same order). Built once, then read-only and
// shared by all workers.
struct CollisionLibrary {
  std::vector<CollisionModel> models;
  // Closest-point / inside queries on each asset's render mesh (same order), for measuring
  // penetration and floating of settled scenes on the meshes that are rendered.
  std::vector<std::shared_ptr<const SurfaceQuery>> surfaces;
  int num_decomposed = 0;  // decompositions computed in this build
  int num_from_cache = 0;  // decompositions read from the cache
  std::string cache_dir;   // where decompositions were cached ("" if caching failed)

  // Builds the models (decompositions on `jobs` threads, 0 = all cores). Cache problems are
  // warnings (a corrupt entry is recomputed), never errors.
  static CollisionLibrary Build(const AssetLibrary& assets, const PhysicsOptions& options,
                                int jobs = 0, std::vector<std::string>* warnings = nullptr);
};

// The outcome of one scene's physics.
struct SettledScene {
  std::vector<SceneObject> objects;  // resting objects only (removed ones are dropped)
  std::vector<int> asset_of_object;  // library index of objects[i]
  BinRecord bin;
  PhysicsRecord physics;
  double table_z_m = 0.0;     // world z of the table top
  int sim_steps = 0;          // steps taken (for benchmarks)
  MeshContacts contacts;      // render-mesh penetration and floating of `objects` (same order)
  MeshSeparation separation;  // what the render-mesh rest moved
  bool static_rest = false;   // Bullet's bodies rested through the undamped check
};

// The number of objects scene `scene_index` of `seed` drops (what SimulateScene draws first),
// without simulating it: schedulers start the heaviest scenes first.
int SceneObjectCount(const ObjectSamplingOptions& object_options, uint64_t seed,
                     int64_t scene_index);

// Samples a bin and objects for (seed, scene_index), drops the objects and simulates until
// they settle or max_sim_time_s passes. Objects whose centre of mass ends outside the bin's
// inner box (including on a wall top) are removed, counted, and the rest settled again (a
// fresh max_sim_time_s, up to 3 rounds).
// Then the render meshes are separated (if mesh_separation_m > 0). `settled` in the result
// means: calm (or still, settle_still_m) for settle_duration_s, then (if static_check_s > 0)
// statically resting through the undamped check, and (if settle_mesh_tolerance_m > 0) the
// render meshes within it.
// max_penetration_m, max_float_m and each object's penetration_m / float_m are measured on
// the render meshes after the separation.
// `start_world_from_object` (tests): if given, its size is the object count and object i
// starts at that pose (mesh frame in world) instead of a random drop.
SettledScene SimulateScene(const AssetLibrary& assets, const CollisionLibrary& collision,
                           const BinOptions& bin_options,
                           const ObjectSamplingOptions& object_options,
                           const PhysicsOptions& physics_options, uint64_t seed,
                           int64_t scene_index,
                           const std::vector<Eigen::Matrix4d>* start_world_from_object = nullptr);

}  // namespace bingrasp
