# The default scenario with latency compensation: each decision's rollouts start from the state
# the rollout model predicts for when its plan takes effect (the running plan advanced one
# period from the estimate), not from the estimate at the measurements. Compare:
#   drake-hand experiment --scenario diagrams/latency_compensation.yaml --sensing proximity
controller:
  latency_compensation: true
