# Beyond the paper: a non-round object (70 mm square prism). Its yaw matters, so the particle
# filter estimates (x, y, theta).
object:
  shape: !Box {size: [0.07, 0.07, 0.14]}
  mass: 0.15
  initial_xy: [-0.04, 0.045]
  goal_xy: [0.04, 0.045]
estimator:
  state: xytheta
