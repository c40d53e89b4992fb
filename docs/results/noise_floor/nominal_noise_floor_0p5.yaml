# The default scenario with the estimator's displacement-keyed motion noise
# (estimator.motion_noise_floor, beyond the paper): the noise grows with the expected
# displacement, from a quarter of the paper's 0.8 mm per update when the motion model moves the
# object by nothing to the full 0.8 mm from a displacement of 0.8 mm per update (24 mm/s) up.
# Aimed at the estimate that diffuses away from a still object where no beam sees it (issue 14;
# docs/results/noise_floor/plan.md): with the paper's noise at every update and a finger on one
# side only, the penetration check turns the random walk into a drift away from the finger.
# Unlike still_noise.yaml it keys on what the motion model predicts for the object, not on
# whether a joint moved, so a stalled hand's small joint moves keep the small noise.
# Tuning run (docs/results/noise_floor/plan.md, second step): floor 0.5.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  motion_noise_floor: 0.5
