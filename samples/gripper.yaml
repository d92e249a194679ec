# bingrasp gripper: a ReC-Gripper-like multi-functional gripper (DESIGN.md "Gripper model"):
# a suction cup on a reciprocating rod between two parallel fingers that can turn by 90 deg.
# Every length in metres, angles in degrees, pressure in pascals, forces in newtons.
# Gripper frame: origin at the cup lip centre with the cup extended (s_out), +z along the
# approach (towards the object), +x the fingers' closing direction (f_dft), flat side +y.
# The values are plausible for a real gripper, not measurements of the paper's prototype.
name: rec-gripper-default
# Geometry type: which shapes the parts below sweep (annotate/gripper_geometry.h).
type: rec

suction:
  # Lip radius: SuctionNet-1Billion labels with a 1 cm ring; 20 mm diameter bellows cups
  # are a common bin-picking size.
  cup_radius_m: 0.010
  # Lip samples: SuctionNet's 72-gon (a 0.87 mm chord on a 10 mm ring).
  ring_points: 72
  # Concentric inner rings probing for holes and bumps (MetaGraspNet checks both).
  inner_rings: 3
  # Max lip deformation between first and last ring contact; a bellows lip conforms by a
  # few mm (SuctionNet fails a point rising > 5 mm; 3 mm is a stiffer silicone lip).
  seal_tolerance_m: 0.003
  # Vacuum below ambient: 60 kPa is the usual working level of a single-stage ejector
  # (Dex-Net 3.0's V is the same order); force = pressure * pi r^2 = 18.8 N for r = 10 mm.
  vacuum_pressure_pa: 60000.0
  # Lip-surface Coulomb friction of silicone/NBR on cardboard or plastic (0.4-0.8).
  lip_friction: 0.5
  # Max angle between the approach and the reference axis (issue 5 default: 60 deg).
  max_approach_angle_deg: 60.0
  # How far s_out pushes the cup past the fingertips (ReC-Gripper's reciprocating rod).
  stroke_m: 0.040
  # Bellows height: a 1.5-fold bellows of this size is ~15 mm tall.
  cup_height_m: 0.015
  # Rod behind the cup: a 12 mm cylinder rod.
  rod_radius_m: 0.006
  # The approach starts this far from the contact (pre-grasp pose of a picking cycle).
  standoff_m: 0.10

finger:
  # Robotiq 2F-85: 85 mm stroke, fingertip pads ~22 mm wide.
  max_opening_m: 0.085
  min_opening_m: 0.002
  width_m: 0.020
  thickness_m: 0.008
  # Finger length below the housing (2F-85 fingertips reach ~45 mm past the palm).
  length_m: 0.045
  # Rubber pad friction (the friction cone half-angle is atan(mu) = 26.6 deg).
  friction: 0.5
  # Squeezing force per finger: the 2F-85 is rated 20-235 N; 40 N is a gentle setting.
  grip_force_n: 40.0
  # Grasp depths below the surface tried for each finger grasp (GraspNet tries 4).
  grasp_depths_m: [0.005, 0.010, 0.020, 0.030]

housing:
  # Palm and actuator block above the fingers; the flat side (+y) has no protrusions and
  # sits 20 mm from the cup axis, so the cup reaches to 20 mm of a wall in avoidance mode.
  size_x_m: 0.110
  size_y_m: 0.070
  height_m: 0.120
  flat_side_offset_m: 0.020
