task: {timeout_after_contact: 30.0}
controller:  # today's rollout model and lookahead, with the paper's selection rule and next-period latency
  horizon_step: 0.04
  rollout_time_step: 0.04
  rollout_object_base: free
  rollout_contact_approximation: sap
