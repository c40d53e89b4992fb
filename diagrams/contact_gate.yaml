# The default scenario with the estimator's contact gate (estimator.motion_contact_gate_mm,
# beyond the paper): while the fingers touch the estimated object, particles farther than 5 mm
# from every fingertip pad and finger link take neither the motion model's displacement nor its
# noise ("an object that no finger touches does not move": the table holds it). Aimed at the
# estimate that runs ahead of a held object where no beam sees it (issue 14). 5 mm: about twice
# the realistic world's pose error, so the particles of a good estimate of a touched object are
# all inside it, while a cloud cut off on the fingers' side can spread at most that far from
# them. Compare: drake-hand experiment --scenario diagrams/contact_gate.yaml
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
estimator:
  motion_contact_gate_mm: 5.0
