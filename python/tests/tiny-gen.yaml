# A tiny generation config for the Python tests: two scenes of four objects, two 160x120
# views each (same field of view as the 640x480 default).
dataset:
  scenes: 2
  seed: 11
objects:
  count: [4, 4]
camera:
  views: 2
  width_px: 160
  height_px: 120
  fx_px: 153.75
  fy_px: 153.75
  cx_px: 79.5
  cy_px: 59.5
