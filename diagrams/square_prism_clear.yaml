# square_prism with the box 10 mm farther from the palm plate (y = 55 mm; its faces 20 mm from
# the plate). At y = 45 mm (square_prism.yaml) the 70 mm box's faces are 10 mm from the plate and
# its half-diagonal is 49.5 mm: the approach pushes it 5.8 mm toward the palm and turns it 7.8
# degrees, its corner comes to rest on the plate (signed distance -0.2 mm), and friction there
# and the pads' squeeze hold it (docs/analysis/square_prism/README.md).
object:
  shape: !Box {size: [0.07, 0.07, 0.14]}
  mass: 0.15
  initial_xy: [-0.04, 0.055]
  goal_xy: [0.04, 0.055]
estimator:
  state: xytheta
