# The default scenario with the push boost (controller.push_boost, beyond the paper): after three
# decisions in a row whose plan fell short of its predicted progress toward the goal by more
# than 1 mm, the servos' Goal Current rises to 2x servo.current_limit (0.6 A: the XM430's
# current-based position mode, under a Current Limit register of servo.current_boost_max x
# 0.3 A) until the estimate is within 2 mm of the goal; the rollouts keep the nominal current.
# Aimed at the heavy and grippy objects that the nominal current cannot push (the
# generalization benchmark's boxes; docs/results/push_boost/plan.md, docs/controller.md).
# Compare: drake-hand experiment --scenario diagrams/push_boost.yaml; on the generalization
# benchmark or the realistic world add the same fields with --scenario-text:
#   --scenario-text "{servo: {current_boost_max: 2.0},
#                     controller: {push_boost: 2.0, push_boost_release: 0.002}}"
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
servo:
  current_boost_max: 2.0
controller:
  push_boost: 2.0
  push_boost_release: 0.002
