# The generalization ranges with boxes of 35-45 mm, the largest the approach grasps without
# clipping at every start the benchmark draws (plan.md): `--ranges` for the runs of plan.md.
box_side: [0.035, 0.045]
