# The default scenario with the estimator's still-hand noise (estimator.still_noise_scale, beyond
# the paper): at an update where no finger joint moved by more than 1.5 encoder counts, the
# motion noise is a tenth of the paper's. Aimed at the estimate that diffuses away from a still
# object where no beam sees it (issue 14; docs/results/still_noise/plan.md): with the fingers on
# one side only, the penetration check turns the random walk into a drift away from them. 0.1:
# 0.08 mm per update, enough to keep the particles distinct while the hand holds still.
# Compare: drake-hand experiment --scenario diagrams/still_noise.yaml
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  still_noise_scale: 0.1
