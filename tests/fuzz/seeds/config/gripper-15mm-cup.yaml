# The default gripper (samples/gripper.yaml) with a 15 mm radius (30 mm) bellows cup, e.g.
# to re-label a dataset and compare: a larger cup pulls 2.25x harder (42.4 N at 60 kPa) and
# resists more torque (limit ~ r (V - m g)), so heavy objects taken off-centre succeed more,
# but the ring needs flatter surfaces (sagitta r^2 / 2R) and more room from edges.
# Units: metres, degrees, pascals, newtons. Fields not given keep the defaults of gripper.h.
name: rec-gripper-15mm-cup

suction:
  cup_radius_m: 0.015          # 30 mm diameter bellows cup
  ring_points: 108             # same ~0.87 mm lip spacing as the 72-gon on 10 mm
  inner_rings: 3
  seal_tolerance_m: 0.003      # same lip material as the default
  vacuum_pressure_pa: 60000.0  # same ejector
  lip_friction: 0.5
  max_approach_angle_deg: 60.0
  stroke_m: 0.040
  cup_height_m: 0.020          # a 30 mm bellows is taller
  rod_radius_m: 0.006
  standoff_m: 0.10

finger:
  max_opening_m: 0.085
  min_opening_m: 0.002
  width_m: 0.020
  thickness_m: 0.008
  length_m: 0.045
  friction: 0.5
  grip_force_n: 40.0
  grasp_depths_m: [0.005, 0.010, 0.020, 0.030]

housing:
  size_x_m: 0.110
  size_y_m: 0.070
  height_m: 0.120
  flat_side_offset_m: 0.020
