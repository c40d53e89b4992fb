# diagrams/realistic.yaml with the servos' current limit at 0.45 A instead of 0.3 A (1.5x: about
# 3.7 N at a pad instead of 2.5 N, docs/hand_design.md), and the world's effective current
# scaled with it (-20 % / +10 % around the limit, as there: [0.36, 0.495] A; each seed draws the
# same relative value). Every other field as in diagrams/realistic.yaml. A measurement
# (docs/results/servo_current/plan.md), not the default.
# The paper's experiment in a world that differs from the models (docs/realistic_world.md).
# The object, the task, the estimator and the controller are the default scenario's (nominal
# models: 1.5 mm sensor noise is what the filter's 5 mm sigma covers, friction 0.3/1.2, 150 g,
# radius 40 mm, 0.3 A). The simulated station instead draws, per trial from the trial's seed,
# each value below uniformly from its [lo, hi] range.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
world:
  # Object-table Coulomb friction: a printed or turned plastic cylinder on a laminate or
  # wooden table top, static coefficients 0.2-0.5 (the model's 0.3 inside).
  table_friction: [0.2, 0.5]
  # Object-pad friction: cast PDMS silicone pads (10:1 mix, the paper) on a plastic object;
  # silicone grips at 0.8-1.6 depending on cleanliness and normal force (model 1.2).
  pad_friction: [0.8, 1.6]
  # The paper gives no mass: +-20 % around the model's 150 g.
  object_mass: [0.12, 0.18]
  # Manufacturing tolerance of the object: +-1.5 % (+-0.6 mm on the 40 mm radius).
  object_scale: [0.985, 1.015]
  # VL6180X noise through the silicone cover: from the model's 1.5 mm up to the 5 mm the
  # paper's filter assumed for its real sensors (sigma = 5 mm).
  tof_noise_std_mm: [1.5, 5.0]
  # Glitches (crosstalk from the cover below 20 mm, where the VL6180X's crosstalk
  # compensation does not apply, I2C errors, stray returns): up to the filter's w2 = 5 %.
  tof_glitch_probability: [0.005, 0.05]
  # The real detection zone is a thin cone (the paper: a radius of a few mm at the
  # fingertip's scale); the filter keeps its infinitesimal beam.
  tof_cone_half_angle_deg: [2.0, 10.0]
  # Tendon tension: the servo limits current, but the torque per ampere and the tendon's
  # routing friction vary; -20 % / +10 % around the model's 0.3 A.
  servo_current_limit: [0.36, 0.495]
  # Per-sensor range offset: light crosses ~15 mm of PDMS (refractive index ~1.4) before the
  # fingertip surface, a ~6 mm longer optical path that a calibration removes only up to a
  # residual; each sensor draws its own offset.
  tof_offset_mm: [-3.0, 3.0]
servo:
  current_limit: 0.45
