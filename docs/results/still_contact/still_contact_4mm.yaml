# The default scenario with the still-contact check of diagrams/still_contact.yaml at a 4 mm
# gate (docs/results/still_contact/plan.md, step 3).
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  still_contact_mm: 4.0
