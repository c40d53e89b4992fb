# The default scenario with the paper's 2 s lookahead: 10 horizon steps of 0.2 s (one control
# period each, the paper's "execute the first action"), the rollout plant still stepping at
# 0.1 s (two plant steps per horizon step), which met the fidelity target in `bench mppi`
# (1.45 / 1.69 mm per period / over the lookahead) at 1.7-1.8x the default's decision time.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  horizon_step: 0.2
  rollout_time_step: 0.1
