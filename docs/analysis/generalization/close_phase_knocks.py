"""Cylinders pushed away from the goal before MPPI starts: the close phase winds each finger until
its pad touches the object at the *estimate* (drake_hand/control/controller.py, CLOSE), so an
estimate off toward one finger makes the other finger shove the object. Reads the
generalization benchmark's trial files (no run): per cylinder, its displacement toward the goal
from the start to MPPI's first decision, the estimate's x error and spread just before the close
phase ends, and the drawn ToF cone. Run from the repository root:

    python docs/analysis/generalization/close_phase_knocks.py DIR [DIR ...]
"""
import glob
import json
import sys

import numpy as np
from scipy import stats

rows = []
for directory in sys.argv[1:]:
    for f in sorted(glob.glob(f"{directory}/trials/*.json")):
        d = json.load(open(f))
        if d["task"]["shape"] != "cylinder":
            continue
        s = d["series"]
        t, ph = np.array(s["t"]), np.array(s["phase"])
        true, est = np.array(s["true_xy"]) * 1e3, np.array(s["est_xy"]) * 1e3
        std = np.array(s["est_std"]) * 1e3
        i_mppi = int(np.argmax(ph >= 1))
        toward = np.sign(d["goal_xy"][0] - true[0, 0])
        i_before = max(0, int(np.searchsorted(t, t[i_mppi] - 0.8)))  # before the close phase's push
        rows.append({"seed": d["seed"], "success": bool(d["success"]),
                     "moved_toward_goal_mm": float((true[i_mppi, 0] - true[0, 0]) * toward),
                     "est_x_error_mm": float((est[i_before, 0] - true[i_before, 0]) * toward),
                     "est_x_std_mm": float(std[i_before, 0]),
                     "cone_deg": d["world"]["tof_cone_half_angle_deg"]})
knocked = [r for r in rows if r["moved_toward_goal_mm"] < -3.0]
other = [r for r in rows if r["moved_toward_goal_mm"] >= -3.0]
print(f"{len(rows)} cylinders; pushed > 3 mm away from the goal before MPPI: {len(knocked)} "
      f"({sum(r['success'] for r in knocked)} of them reached the goal), the others "
      f"{sum(r['success'] for r in other)} of {len(other)}")
for r in knocked:
    print(f"  {r['seed']}: {r['moved_toward_goal_mm']:+.1f} mm, estimate x error (toward the goal) "
          f"{r['est_x_error_mm']:+.1f} mm, spread {r['est_x_std_mm']:.1f} mm, cone "
          f"{r['cone_deg']:.1f} deg, {'success' if r['success'] else 'FAILED'}")
u = stats.mannwhitneyu([r["cone_deg"] for r in knocked], [r["cone_deg"] for r in other])
print(f"cone: knocked median {np.median([r['cone_deg'] for r in knocked]):.1f} deg, others "
      f"{np.median([r['cone_deg'] for r in other]):.1f} deg (Mann-Whitney p = {u.pvalue:.2g})")
e = stats.mannwhitneyu([r["est_x_error_mm"] for r in knocked], [r["est_x_error_mm"] for r in other])
print(f"estimate x error toward the goal before the close: knocked median "
      f"{np.median([r['est_x_error_mm'] for r in knocked]):+.1f} mm, others "
      f"{np.median([r['est_x_error_mm'] for r in other]):+.1f} mm (p = {e.pvalue:.2g})")
