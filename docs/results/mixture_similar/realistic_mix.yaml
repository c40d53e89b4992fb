object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
world:
  table_friction: [0.2, 0.5]
  pad_friction: [0.8, 1.6]
  object_mass: [0.12, 0.18]
  object_scale: [0.985, 1.015]
  tof_noise_std_mm: [1.5, 5.0]
  tof_glitch_probability: [0.005, 0.05]
  tof_cone_half_angle_deg: [2.0, 10.0]
  servo_current_limit: [0.24, 0.33]
  tof_offset_mm: [-3.0, 3.0]
estimator:
  motion_mixture: adaptive
