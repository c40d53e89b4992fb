# The default scenario with the mixture motion model beyond the paper (issue 14): at an update
# that moves the object, a share of the particles stays put, adapted to how well "it did not
# move" explains the readings (estimator.motion_mixture: adaptive). Compare with the default
# (motion_mixture: none, the paper's) on tuning seeds:
#   drake-hand experiment --scenario diagrams/motion_mixture.yaml --sensing proximity,tactile
estimator:
  motion_mixture: adaptive
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
