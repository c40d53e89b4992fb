"""Would longer fingers reach the benchmark's boxes without clipping them? For candidate link
lengths (proximal L0, middle L1, distal joint to module-arc centre L_TIP; the hand's are 90 / 50
/ 35 mm, drake_hand/hand/hand_sdf.py), the deepest approach overlap beyond the grasp's squeeze
(`drake_hand.hand.grasp.approach_overlaps`) for 60-75 mm boxes and 35-50 mm cylinders across the
benchmark's start ranges, and whether the paper's task stays feasible (the preset grasp pinches
the default cylinder with both pads on opposite sides along its path, as
tests/test_task_feasibility.py checks for the hand). Kinematic only: no trial is run. The link
lengths are patched into the SDF generator (a scenario with a non-default fingertip layout, off
by 1e-6 degrees, makes the plant parse the generated text). Run from the repository root:

    python docs/analysis/generalization/finger_length_scan.py L0,L1,L_TIP [L0,L1,L_TIP ...]
"""
import copy
import sys

import numpy as np

import drake_hand.hand.hand_sdf as hand_sdf
from drake_hand.hand.grasp import approach_depth_and_squeeze, preset_grasp
from drake_hand.hand.hand_sdf import PALM_EDGE_Y
from drake_hand.hand.kinematics import PAD_RADIUS, FingertipKinematics
from drake_hand.scenario import Box, Cylinder, load_scenario

base = load_scenario("diagrams/realistic.yaml")
base.fingertip.tof_arc_tilt_deg += 1e-6


def excess(kin, shape, abs_x, clearance):
    """(m beyond the squeeze, pads on their own sides) for `shape` started at -abs_x."""
    sc = copy.deepcopy(base)
    sc.object.shape = shape
    half = shape.size[0] / 2 if isinstance(shape, Box) else shape.radius
    sc.object.initial_xy = [-abs_x, PALM_EDGE_Y + clearance + half]
    q = preset_grasp(sc, kin=kin)
    c = kin.pad_centers(q)
    depth, squeeze = approach_depth_and_squeeze(sc, q, kin=kin)
    return depth - squeeze, c[0][0] < -abs_x < c[1][0]


def paper_task_ok():
    """The default cylinder pinched on opposite sides, both pads at R + pad radius, from the
    start to the goal."""
    s = load_scenario()
    s.fingertip.tof_arc_tilt_deg += 1e-6
    kin = FingertipKinematics.make(s)
    worst = 0.0
    for x in (-0.045, -0.02, 0.0, 0.02, 0.045):
        xy = np.array([x, 0.045])
        q = preset_grasp(s, xy, squeeze=0.0, kin=kin)
        c = kin.pad_centers(q)
        d = np.abs(np.linalg.norm(c - xy, axis=1) - (s.object.shape.radius + PAD_RADIUS))
        worst = max(worst, float(d.max()))
        if not c[0][0] < x < c[1][0]:
            return False, worst
    return worst < 1e-3, worst


print("L0 L1 L_TIP | paper task ok (worst pad residual mm) | boxes clipped > 0.5 mm (of 27), "
      "worst mm, pads on wrong sides | cylinders clipped (of 12), worst mm")
for arg in sys.argv[1:]:
    hand_sdf.L0, hand_sdf.L1, hand_sdf.L_TIP = (float(v) / 1e3 for v in arg.split(","))
    ok, resid = paper_task_ok()
    kin = FingertipKinematics.make(base)  # the patched hand alone
    boxes = [excess(kin, Box(size=[side, side, 0.14]), ax, c)
             for side in (0.06, 0.0675, 0.075) for ax in (0.03, 0.04, 0.05)
             for c in (0.002, 0.0085, 0.015)]
    cyl = [excess(kin, Cylinder(radius=rad, height=0.14), ax, c)
           for rad in (0.035, 0.05) for ax in (0.03, 0.05) for c in (0.002, 0.0085, 0.015)]
    bx = np.array([e for e, _ in boxes]); cx = np.array([e for e, _ in cyl])
    print(f"{arg} | {ok} ({resid*1e3:.2f}) | {int((bx > 5e-4).sum())}, {bx.max()*1e3:.1f}, "
          f"{sum(not s for _, s in boxes)} | {int((cx > 5e-4).sum())}, {cx.max()*1e3:.1f}",
          flush=True)
