# The default scenario with the real-time controller's deadline off (controller.realtime_deadline
# 0: every decision rolls out all its samples however late), for the comparison in plan.md.
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
controller:
  realtime_deadline: 0.0
