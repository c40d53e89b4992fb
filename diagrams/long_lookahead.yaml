# A controller variant: MPPI horizon steps of 0.08 s, so the 10-step horizon looks
# 0.8 s ahead (the default is 0.04 s, 0.4 s), and the paper's selection rule without the stall
# rule. Compare (README, "Choosing the lookahead and the stall rule"):
#   drake-hand experiment --scenario diagrams/long_lookahead.yaml --sensing proximity
controller:
  horizon_step: 0.08
  stall_decisions: 0
