# The default scenario with the still-contact check of diagrams/still_contact.yaml applied
# only once no joint has moved for 0.5 s (docs/results/still_contact/plan.md, step 2).
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  still_contact_mm: 2.0
  still_contact_after_s: 0.5
