task: {timeout_after_contact: 30.0}
controller: {horizon_step: 0.1, rollout_time_step: 0.1, rollout_object_base: planar, rollout_contact_approximation: lagged, rollout_planar_damping: [10.0, 10.0, 0.05]}
