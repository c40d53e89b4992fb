# bench mppi --scenario docs/results/session11/similar_0p2s_steps.yaml: the paper's 2 s lookahead as 10 steps of 0.2 s (rollout plant steps of 0.2 s), similar contact.
controller:
  rollout_time_step: 0.2
  horizon_step: 0.2
