# Step 1 of docs/results/still_contact/plan.md (diagrams/still_contact.yaml at fc6d6de): the
# default scenario with the estimator's still-contact check (estimator.still_contact_mm,
# beyond the paper): a finger touches the estimate when the mean is within 2 mm of its pad or
# links, a flag that holds while none of the finger's joints moves; at an update at which no
# joint moves, the particles farther than 2 mm from a touching finger get zero weight, as the
# penetrating ones do. Aimed at the estimate that runs away from a still object where no beam
# sees it (issue 14; docs/results/still_contact/plan.md): the penetration check rejects the
# particles that move into a finger, and nothing rejected those that leave one.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  still_contact_mm: 2.0
