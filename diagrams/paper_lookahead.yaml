# The default scenario with the paper's 2 s lookahead (issue 11's moonshot): 10 MPPI horizon
# steps of one 0.2 s control period each (the paper's "execute the first action"). The first
# period's rollout steps stay at the default's 0.1 s (what executes before the next decision);
# the remaining 1.8 s run in 0.2 s plant steps of a second rollout plant
# (controller.rollout_time_step_beyond_period), 11 plant steps per rollout against 20 with
# 0.1 s throughout (docs/controller.md, "The paper's 2 s lookahead"). Compare:
#   drake-hand bench mppi --variant paper_lookahead=diagrams/paper_lookahead.yaml
#   drake-hand experiment --scenario diagrams/paper_lookahead.yaml --sensing proximity
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  horizon_step: 0.2
  rollout_time_step: 0.1
  rollout_time_step_beyond_period: 0.2
