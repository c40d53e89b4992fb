task: {timeout_after_contact: 30.0}
controller:  # the previous design (diagrams/previous_controller.yaml) on 2 rollout processes: identical rollouts, faster
  horizon_step: 0.04
  rollout_time_step: 0.04
  rollout_object_base: free
  rollout_contact_approximation: sap
  selection: min_sample
  latency: instant
