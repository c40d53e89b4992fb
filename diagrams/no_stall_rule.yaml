# The controller before issue 11 without its stall rule (controller.stall_decisions: 0):
# configuration costs from the cheapest sample and commands taking effect at the decision's
# instant, as its comparison in docs/results/previous_controller/ was measured.
# Compare:
#   drake-hand experiment --scenario diagrams/no_stall_rule.yaml
controller:
  stall_decisions: 0
  selection: min_sample
  latency: instant
