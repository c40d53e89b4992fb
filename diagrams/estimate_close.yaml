# The default scenario with the close phase as it was before its load stop became the default:
# after the approach each finger winds at 0.25 rad/s of the spool until its pad touches the
# object *at the estimate*, and only there (controller.close_contact_tension: 0, off). An
# estimate off before contact (a wide ToF cone) then lets a finger that already touches the
# object shove it (docs/results/close_contact/, docs/results/slow_close/, docs/controller.md).
# In the default task the close ends at its first decision in most seeds, so the two are
# mostly the same trial; on the generalization benchmark set the fields with --scenario-text:
#   drake-hand generalize --scenario-text "{controller: {close_contact_tension: 0.0, close_rate: 0.25}}"
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  close_contact_tension: 0.0
  close_rate: 0.25
