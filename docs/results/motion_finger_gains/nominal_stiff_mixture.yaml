# The default scenario (nominal world) with the motion model's 30x stiffer finger PD and the
# adaptive mixture (a share of the particles stays put when the replay moves the object)
# (docs/results/motion_finger_gains/plan.md, second arm).
estimator:
  motion_finger_gains: [600.0, 15.0]
  motion_mixture: adaptive
