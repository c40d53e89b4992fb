# The default scenario with the close phase's load stop (controller.close_contact_tension,
# beyond the paper): after the approach, a finger of the close phase also stops once its tendon
# tension has risen by 10 N since the close began, read from the servo's position lag (the
# plan's last command minus the measured spool angle, times servo.kp / tendon.spool_radius),
# not only where its pad touches the object at the estimate. Aimed at the estimate off before
# contact (a wide ToF cone) that lets a finger already touching the object shove it
# (docs/results/close_contact/plan.md, docs/controller.md). In the default task it rarely fires;
# on the generalization benchmark add the field with --scenario-text:
#   drake-hand generalize --scenario-text "{controller: {close_contact_tension: 10.0}}"
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  close_contact_tension: 10.0
