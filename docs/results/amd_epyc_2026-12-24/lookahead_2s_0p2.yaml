controller:
  horizon_step: 0.2
  rollout_time_step: 0.2
