# Default generation config of bingrasp-gen (every key optional; units in the names).
dataset:
  scenes: 10              # scenes to make (--scenes overrides)
  seed: 20240513          # dataset seed (--seed overrides); same seed -> same bytes
  first_scene: 0          # index of the first scene (shards of one dataset)
  jobs: 0                 # worker threads, 0 = all cores (--jobs overrides)
  deflate_level: 4        # HDF5 image compression, 0..9

bin:
  inner_size_x_m: [0.50, 0.60]   # inner length, uniform per scene
  inner_size_y_m: [0.35, 0.40]   # inner width
  wall_height_m: 0.25            # inner floor to wall top (the paper's bins: 25 cm deep)
  wall_thickness_m: 0.01         # walls and floor
  position_jitter_m: 0.02        # bin centre offset from the world origin, each of x and y
  yaw_jitter_deg: 5              # bin rotation about z
  friction: 0.5                  # bin and table
  restitution: 0.1

objects:
  count: [5, 25]                 # objects per scene, drawn from the manifest by weight
  scale_jitter: [1.0, 1.0]       # size multiplier on the mesh's unit (mass follows its cube)

physics:
  step_hz: 240                   # simulation rate
  max_sim_time_s: 16             # cap on simulated time per scene (12 left 3 of 60 YCB piles moving)
  settle_linear_speed_m_s: 0.01  # settled: all objects slower than 1 cm/s ...
  settle_angular_speed_rad_s: 0.1  # ... and 0.1 rad/s ...
  settle_duration_s: 0.5         # ... for 0.5 s ...
  settle_still_m: 0.001          # ... or nothing moved more than 1 mm in those 0.5 s (jitter in place)
  static_check_s: 0.3            # then still this long with extra damping off, nothing asleep (0 = no check):
  static_tolerance_m: 0.001      #   no point moving more than this
  mesh_separation_m: 0.0005      # > 0: then the render meshes are moved apart / lowered until
                                 #   no overlap or float exceeds this (gen/mesh_contact.h)
  settle_mesh_tolerance_m: 0.001 # > 0: settled also means render-mesh overlap and float <= this
  spawn_clearance_m: 0.02        # gap below each spawn wave
  wave_size: 8                   # objects dropped together
  wave_interval_s: 0.3           # simulated time between waves
  solver_iterations: 30
  collision_margin_m: 0.001      # hulls are shrunk by it (parts with sharp edges by 1/2 or 1/4 of it)
  linear_damping: 0.05
  angular_damping: 0.2
  rolling_friction: 0.01         # lever arm (m) of rolling resistance: cans stop rolling
  flat_sided_box_fill: 0.9       # boxes (proxy fills >= this of its box, not plates) roll
  flat_rolling_friction: 0       #   with this: 0.01 held them on edges, 0.001 at 43/47 deg
  sleep_after_s: 0.3             # a body calm this long sleeps until something hits it
  inertia_scale: 2.0             # inertia multiplier: steadies small light objects
  min_sim_mass_kg: 0.3           # lighter objects simulated this heavy (mass ratios ~100 jitter);
                                 #   scenes and labels keep each object's own mass
  settle_damping_after_s: 1.0    # after the last wave has fallen this long ...
  settle_linear_damping: 0.9     # ... damping (1/s) rises to these, draining a pile's creep
  settle_angular_damping: 0.9
  gravity_m_s2: 9.81             # m/s^2
  hull_max_vertices: 512         # per convex hull: the fewest (32, 64, ...) that leave the mesh
  hull_tolerance_m: 0.0003       #   at most this outside the simulated surface
  concave_volume_ratio: 0.8      # volume / hull volume below this ...
  concave_min_missing_volume_m3: 5.0e-5  # ... and cavities of 50 ml or more ...
  concave_min_gap_m: 0.01        # ... or the hull 10 mm or more off the mesh -> decomposition
  decomposition_max_parts: 8     # convex parts per decomposed object
  decomposition_cavity_parts: 0  # > 8 (e.g. 16): then cut parts that fill a cavity (cups,
                                 #   bowls) up to this many in all; slower settling
  decomposition_max_triangles: 3000  # mesh simplified to about this before HACD
  cache_dir: ""                  # "" = $BINGRASP_CACHE_DIR, $XDG_CACHE_HOME/bingrasp or ~/.cache/bingrasp

# ---- rendering (gen/camera_sampler.h, gen/render.h, gen/sensor.h) ----
camera:                          # a wrist camera above the bin looking roughly down
  views: 8                       # views per scene (the paper: 8)
  width_px: 640
  height_px: 480
  fx_px: 615                     # L515 colour stream at 640x480: fx ~ fy ~ 615 px
  fy_px: 615
  cx_px: 319.5                   # principal point (default: image centre)
  cy_px: 239.5
  focal_jitter: 0.0              # fx, fy scaled by 1 + U(-j, j) per view
  principal_jitter_px: 0.0       # cx, cy shifted by U(-j, j) px per view
  distance_m: [0.45, 0.75]       # camera to its look-at point on the bin floor
  tilt_max_deg: 20               # optical axis from straight down (uniform on the cap)
  look_at_jitter_m: 0.05         # look-at point: floor centre + U(-j, j) in x and y
  roll_deg: [-180, 180]          # about the optical axis

render:                          # lights and domain randomisation; [lo, hi] = uniform
  lights: [1, 4]                 # per scene
  area_light_prob: 0.5           # a light is a horizontal disc (soft shadows) ...
  area_radius_m: [0.05, 0.25]    # ... of this radius; else a point light
  light_height_m: [0.8, 2.0]     # above the bin floor
  light_offset_max_m: 1.0        # horizontal offset from the bin centre, each of x, y
  intensity: [0.5, 1.2]          # irradiance at 1 m, relative (1 = full scale on white)
  colour_temp_k: [3000, 7500]    # light colour (blackbody fit)
  ambient: [0.08, 0.3]           # ambient irradiance, relative
  hue_jitter_deg: 12             # object colour: hue +- ...
  saturation_jitter: 0.15        # ... saturation x (1 +- j) ...
  value_jitter: 0.2              # ... value x (1 +- j)
  procedural_texture_prob: 0.2   # object texture replaced by checker/stripes/noise/speckle
  bin_texture_prob: 0.5          # bin gets a procedural texture (or an image, see below)
  table_texture_prob: 0.7
  texture_dir: ""                # folder of .png/.jpg for bin/table ("" = procedural only)
  texture_image_prob: 0.5        # with texture_dir: chance of an image over a pattern
  exposure_ev: [-0.5, 0.5]       # per view, stops
  rgb_noise: [0.0, 0.02]         # per view, sigma in sRGB [0, 1] units
  blur_px: [0.0, 0.8]            # per view, Gaussian sigma, pixels
  specular: [0.02, 0.15]         # Blinn-Phong weight of plain surfaces
  shininess: [10, 80]            # Blinn-Phong exponent
  metallic_specular: 0.85        # material 1: mirror reflection weight
  transparent_transmission: 0.85 # material 2: light passing each glass surface
  max_transparent_layers: 6      # glass surfaces a ray passes before it stops
  background: [0.02, 0.2]        # grey where a ray hits nothing

sensor:                          # faults on `depth` (depth_gt stays exact); see gen/sensor.h
  profile: l515                  # none | l515 | d435 | kinect (gen/sensor_profile.h)
  l515:                          # RealSense L515 (the paper's camera), time of flight
    sigma_base_m: 0.0005         # axial sigma = base + per_m * z (2 mm at 1 m; our choice
    sigma_per_m: 0.0015          #   inside the datasheet's precision figure at 1 m)
    edge_threshold_m: 0.01       # neighbour jump that makes a depth edge
    flying_pixel_prob: 0.5       # edge pixel mixes both returns: z between them
    grazing_start_deg: 70        # dropout from 0 here to 1 at 90 deg incidence
    dark_albedo: 0.04            # below this linear albedo returns get weak ...
    dark_dropout_prob: 0.6       # ... up to this dropout on black
    specular_dropout_prob: 0.3   # metallic surfaces
    transparent_hole_prob: 0.5   # glass: holes (in blobs), else the depth behind it
    quantisation_m: 0.00025      # the L515 depth unit (4000 per metre)
    min_range_m: 0.25            # datasheet range
    max_range_m: 9.0
  # Only the chosen profile's block is read (another profile's block is an error). The
  # other profiles: d435 (RealSense D435, active stereo, Intel D400 tuning paper) and kinect
  # (Kinect v1, Nguyen, Izadi & Lovell 2012); `bingrasp-gen --help` lists their keys, with
  # their sources in gen/sensor_d435.cpp and gen/sensor_kinect.cpp.

annotate:                        # analytic labels (annotate/annotate.h); bingrasp-annotate re-labels
  stride: 1                      # label every stride-th pixel; the others copy their block's
  refine_step: 2                 # a 2-pixel lattice first, then exact wherever copying could change a label
  approach: camera_axis          # camera_axis | world_down: reference axis of the approach
  region_edge_distance_m: 0.05   # labels/region: edge this close to a wall ...
  region_corner_distance_m: 0.08 # ... corner this close to two walls
  labelers: [suction, finger, region]  # the labelers to run (annotate/labeler.h)
  smooth_normals: true           # vertex normals where they agree with the face ...
  smooth_normal_max_deg: 30      # ... within this angle
  invalid_depth: keep            # keep | ignore: labels of object pixels without sensor depth
  finger_label:                  # the finger labeller's discretisation
    cell_m: 0.001                # height-map cell
    level_quantum_m: 0.001       # tip levels rounded to this
    world_down_angle_step_deg: 3 # rotated-grid spacing for approach: world_down
    max_grid_cells: 2048         # per side; a coarser cell beyond it
    refine_step: 2               # a 2-pixel lattice first, then exact wherever a cell's bins disagree
    exact_cache: true            # reuse exact contact rays of the same target's grasps (false: same labels, slower)
    push: true                   # labels/finger_push (false: no push pass, no map; ~45 % of the finger time)
