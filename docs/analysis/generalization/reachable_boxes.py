"""Which boxes the approach grasps without clipping them: for box sides and starts across the
generalization benchmark's start |x| and palm clearance ranges, the deepest overlap of a finger
link with the box during the controller's approach stages (distal, middle, proximal:
`drake_hand.hand.grasp.approach_depth_and_squeeze`, SceneGraph signed distances), against the
preset grasp's own squeeze (its deepest pad gap, about 2 mm). Kinematic only: no trial is run. Run from the
repository root:

    python docs/analysis/generalization/reachable_boxes.py [SIDES_MM] > out.txt

SIDES_MM: comma-separated, default 40,45,50,52.5,55,57.5,60,65,70,75.
"""
import sys

import numpy as np

from drake_hand.experiments.generalization import GeneralizationRanges
from drake_hand.hand.grasp import approach_depth_and_squeeze
from drake_hand.hand.hand_sdf import PALM_EDGE_Y
from drake_hand.hand.kinematics import FingertipKinematics
from drake_hand.scenario import Box, load_scenario

sides = [float(s) / 1e3 for s in (sys.argv[1] if len(sys.argv) > 1 else
                                  "40,45,50,52.5,55,57.5,60,65,70,75").split(",")]
r = GeneralizationRanges()
xs = np.linspace(*r.start_abs_x, 9)
clears = np.linspace(*r.start_clearance, 5)
base = load_scenario("diagrams/realistic.yaml")
kin = FingertipKinematics.make(base)  # the hand alone: the same for every object
print("side_mm abs_x_mm clearance_mm far_face_mm squeeze_mm deepest_overlap_mm")
for side in sides:
    worst_excess = -np.inf
    for ax in xs:
        for c in clears:
            sc = base
            sc.object.shape = Box(size=[side, side, 0.14])
            sc.object.initial_xy = [-ax, PALM_EDGE_Y + c + side / 2]
            sc.object.initial_theta = 0.0
            depth, squeeze = approach_depth_and_squeeze(sc, kin=kin)
            worst_excess = max(worst_excess, depth - squeeze)
            print(f"{side*1e3:5.1f} {ax*1e3:5.1f} {c*1e3:5.1f} {(ax + side/2)*1e3:6.1f} "
                  f"{squeeze*1e3:6.2f} {depth*1e3:6.2f}", flush=True)
    print(f"# side {side*1e3:.1f} mm: deepest overlap beyond the squeeze {worst_excess*1e3:.2f} mm",
          flush=True)
