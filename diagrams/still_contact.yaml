# The default scenario with the estimator's still-contact check (estimator.still_contact_mm,
# beyond the paper): a finger touches the estimate when the mean is within 4 mm of its pad or
# links, a flag that holds while none of the finger's joints moves; at an update at which no
# joint moves, the particles farther than 4 mm from a touching finger get zero weight, as the
# penetrating ones do. Aimed at the estimate that runs away from a still object where no beam
# sees it (issue 14): the penetration check rejects the particles that move into a finger, and
# nothing rejected those that leave one. The gate was chosen on tuning seeds in three planned
# steps (docs/results/still_contact/plan.md: 2 mm cost pose error in the pushes, a delay let
# the drift start); these runs used this file as docs/results/still_contact/still_contact_4mm.yaml.
# Compare: drake-hand experiment --scenario diagrams/still_contact.yaml
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  still_contact_mm: 4.0
