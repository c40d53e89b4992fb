# The generalization benchmark's ranges with the 60-75 mm boxes its first six evaluation sets
# drew (seeds 10000-10179, docs/results/README.md): `drake-hand generalize --ranges
# diagrams/generalization_large_boxes.yaml`. Every such box start is clipped by the far finger's
# curled pad on its way to the grasp (3-16 mm deep, against the grasp's own 2 mm squeeze), which
# presses the box onto the palm plate: beyond the hand's clean reach
# (docs/analysis/generalization/reachable_boxes.py). The other ranges are the defaults.
box_side: [0.06, 0.075]
