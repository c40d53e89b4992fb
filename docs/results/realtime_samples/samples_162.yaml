# The default scenario with 162 MPPI samples per decision (18 per brake configuration) instead
# of 297: about what a real-time decision rolls out on the family-26 VM when the anytime
# deadline cuts it (168 of 297 on average in session 22's real-time trial). A measurement of
# what real time costs in closed loop, not a proposed setting: docs/results/realtime_samples/plan.md.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  samples: 162
