# The controller before issue 11 ("today's design" in `drake-hand bench mppi`, which applies
# this file on top of the scenario it benchmarks as its baseline): a 0.4 s lookahead (10 horizon
# steps of 0.04 s, one 0.04 s rollout step each), the rollout object a free body on the table
# with SAP contact, BatchEval on two OpenMP threads in one process, configuration costs from the
# cheapest sample, commands taking effect at the instant of the decision, and the close phase
# winding at 0.25 rad/s until the pads touch the object at the estimate (no load stop). Compare:
#   drake-hand experiment --scenario diagrams/previous_controller.yaml --sensing proximity
controller:
  horizon_step: 0.04
  rollout_time_step: 0.04
  rollout_object_base: free
  rollout_contact_approximation: sap
  rollout_contact_approximation_beyond_period: ""
  rollout_time_step_beyond_period: 0.0
  rollout_processes: 1
  workers: 2
  selection: min_sample
  latency: instant
  close_contact_tension: 0.0
  close_rate: 0.25
