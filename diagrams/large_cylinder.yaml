# Beyond the paper (its section VI): a larger, heavier cylinder on the paper's task.
object:
  shape: !Cylinder {radius: 0.05, height: 0.14}
  mass: 0.25
  initial_xy: [-0.04, 0.05]
  goal_xy: [0.04, 0.05]
