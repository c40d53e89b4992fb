# Beyond the paper: start and goal at other places in the workspace (the goal also moves in y).
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.03, 0.055]
  goal_xy: [0.035, 0.035]
