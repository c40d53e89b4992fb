# The default scenario with 108 MPPI samples per decision (12 per brake configuration) instead
# of 297: about what a real-time decision rolled out in the VM's slow spells (73-137 on
# average, docs/results/realtime_deadline/) when the anytime deadline cut it. A measurement of
# what real time costs in closed loop, not a proposed setting: docs/results/realtime_samples/plan.md.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  samples: 108
