# planar rollouts with damping 40 (the planar design's first damping), paper's rule, latency
task: {timeout_after_contact: 30.0}
controller: {horizon_step: 0.1, rollout_time_step: 0.1, rollout_object_base: planar, rollout_contact_approximation: lagged, rollout_planar_damping: [40.0, 40.0, 0.05]}
