# A tiny generation config for the batch checks (tests/batch_test.sh, kill_resume_test.sh,
# slurm_test.sh): three objects, one 96x72 view per scene (same field of view as 640x480).
dataset:
  seed: 7
objects:
  count: [3, 3]
camera:
  views: 1
  width_px: 96
  height_px: 72
  fx_px: 92.25
  fy_px: 92.25
  cx_px: 47.5
  cy_px: 35.5
