"""The approach's overlap with each generalization tuning box at its start (kinematic sweep,
SceneGraph signed distances, stage order distal, middle, proximal as the controller's), with
the preset grasp's pad gaps and whether its far face is beyond the hook's reach.

    python docs/analysis/box_stall/seed_sweep.py 0:100 [cylinders]
"""
import sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, GeneralizationRanges
from approach_overlap import deepest_approach_overlap
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import FingertipKinematics, pad_gaps

a, b = (int(v) for v in sys.argv[1].split(":"))
assert b <= 10000
base = load_scenario("diagrams/realistic.yaml")
for seed in range(a, b):
    sc, task = draw_task(base, GeneralizationRanges(), seed)
    if (task["shape"] == "box") == (len(sys.argv) > 2 and sys.argv[2] == "cylinders"):
        continue
    kin = FingertipKinematics.make(sc)
    q = preset_grasp(sc, kin=kin)
    xy = np.asarray(sc.object.initial_xy)
    gaps = pad_gaps(kin.pad_centers(q), xy, 0.0, sc.object.shape)
    box = task["shape"] == "box"
    worst = deepest_approach_overlap(sc, q)
    half = sc.object.shape.size[0] / 2 if box else sc.object.shape.radius
    print(f"seed {seed:3d} {task['shape']} far side {abs(xy[0]) + half:.4f} m clearance {xy[1] - half:.4f} m gaps {np.round(gaps * 1e3, 1)} mm "
          f"deepest overlap {worst[0] * 1e3:5.1f} mm ({str(worst[1]).split('::')[-1]})", flush=True)
