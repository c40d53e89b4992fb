# A 1 s lookahead within the decision budget (docs/controller.md): the rollout object on a
# PlanarJoint with viscous damping instead of a free body on the table, lagged contact, and
# 10 horizon steps of 0.1 s with one 0.1 s rollout step each (the same plant steps per decision
# as the default's 0.4 s lookahead, each about 0.6x the cost). Better open-loop fidelity than
# the default, worse in closed loop on tuning seeds (docs/pending/README-issue11.md). Compare:
#   drake-hand bench mppi --scenario diagrams/planar_rollouts.yaml
#   drake-hand experiment --scenario diagrams/planar_rollouts.yaml --sensing proximity
controller:
  horizon_step: 0.1
  rollout_time_step: 0.1
  rollout_object_base: planar
  rollout_contact_approximation: lagged
