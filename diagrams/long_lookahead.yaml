# A controller variant: MPPI horizon steps of 0.08 s (two 0.04 s rollout steps of the
# free-body, SAP rollout model), so the 10-step horizon looks 0.8 s ahead, with configuration
# costs from the cheapest sample, no stall rule and no latency. Compare (the comparison of
# docs/results/previous_controller/):
#   drake-hand experiment --scenario diagrams/long_lookahead.yaml --sensing proximity
controller:
  horizon_step: 0.08
  rollout_time_step: 0.04
  rollout_object_base: free
  rollout_contact_approximation: sap
  selection: min_sample
  latency: instant
  stall_decisions: 0
