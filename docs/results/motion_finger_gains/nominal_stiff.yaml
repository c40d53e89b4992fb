# The default scenario (nominal world) with the estimator's motion model replaying the
# measured finger path by a 30x stiffer PD (docs/results/motion_finger_gains/plan.md).
estimator:
  motion_finger_gains: [600.0, 15.0]
