# ToF calibration by `drake-hand calibrate` on the emulated hardware (seed 1 of diagrams/realistic.yaml), 7 x 7 configurations, 2026-12-22
estimator:
  tof_offset_mm: [-1.28, -0.31, 0.47, -0.05, 1.68, -1.39, -1.08, -1.76]
  cone_half_angle_deg: 4.50
