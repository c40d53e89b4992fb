# The default scenario with the paper's configuration selection only: no stall rule
# (controller.stall_decisions: 0). Compare (README, "Choosing the lookahead and the stall rule"):
#   drake-hand experiment --scenario diagrams/no_stall_rule.yaml
controller:
  stall_decisions: 0
