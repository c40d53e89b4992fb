controller:
  horizon_step: 0.2
  rollout_time_step: 0.1
  rollout_time_step_beyond_period: 0.0
