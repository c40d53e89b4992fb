# The default scenario with adaptive rollout resistance (controller.rollout_damping_growth,
# beyond the paper; off by default): after each decision whose plan fell short of its
# predicted progress by more than 1 mm, the rollouts' planar damping grows by 1.25x (at most
# 4x the model's 10 N s/m), and after each that did not it shrinks back by 1.25x (at least 1x).
# Plan and results: docs/results/adaptive_damping/plan.md.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  rollout_damping_growth: 1.25
  rollout_damping_max_scale: 4.0
