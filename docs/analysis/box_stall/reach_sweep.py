"""Where the approach can grasp a box without clipping it: for box starts across |x| (the
generalization benchmark's boxes), the preset grasp's far-finger joints, its pad gaps, and the
deepest overlap (SceneGraph signed distance) of any finger link with the box during the
approach's stages (order distal, middle, proximal) before the grasp.

    python docs/analysis/box_stall/reach_sweep.py SIDE_MM CLEARANCE_MM
"""
import sys
import numpy as np
from drake_hand.scenario import load_scenario, Box
from approach_overlap import deepest_approach_overlap
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import FingertipKinematics, pad_gaps

side = float(sys.argv[1]) / 1e3; clear = float(sys.argv[2]) / 1e3
base = load_scenario("diagrams/realistic.yaml")
for ax in [0.030, 0.034, 0.038, 0.040, 0.042, 0.044, 0.046, 0.048, 0.050]:
    sc = base
    sc.object.shape = Box(size=[side, side, 0.14])
    sc.object.initial_xy = [-ax, clear + side / 2]
    sc.object.initial_theta = 0.0
    kin = FingertipKinematics.make(sc)
    q = preset_grasp(sc, kin=kin)
    gaps = pad_gaps(kin.pad_centers(q), np.asarray(sc.object.initial_xy), 0.0, sc.object.shape)
    worst = deepest_approach_overlap(sc, q)
    print(f"|x| {ax*1e3:4.0f} mm far face {ax*1e3+side*5e2:5.1f} mm  grasp {np.round(q, 2)}  gaps {np.round(gaps*1e3, 1)} mm"
          f"  deepest overlap during the approach {worst[0]*1e3:6.1f} mm ({worst[1]})", flush=True)
