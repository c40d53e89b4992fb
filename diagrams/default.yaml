# The paper's experiment (Lancaster et al., IROS 2022): a cylinder of radius 40 mm and height
# 140 mm moved from 45 mm left of the hand's bisecting plane to 45 mm right of it, 45 mm above
# the finger bases. Every field not given here takes its default (drake_hand/scenario.py).
object:
  shape: !Cylinder {radius: 0.04, height: 0.14}
  initial_xy: [-0.045, 0.045]
  goal_xy: [0.045, 0.045]
