"""The generalization benchmark's lost estimates, read from the trial series on record (no run).

    python docs/analysis/box_stall/lost_estimates.py [TRIAL_DIR ...]

For each trial whose estimate was lost (error above 10 mm for more than 2 s): when, how fast the
object and the estimate moved over the 2 s before (mm/s), the error (estimate - truth, mm, W
frame) at that moment, how far the estimate was ahead along the task's start-goal direction,
the mean number of beams expected on the object over those 2 s, and the distance still to go.
Default: the four evaluation sets of the README's generalization table.
"""
import glob
import json
import sys

import numpy as np

SETS = ["docs/results/step_success/generalization",
        "docs/results/realistic_replication/generalization_second_set",
        "docs/results/generalization_third_set/third_set",
        "docs/results/generalization_fourth_set/fourth_set"]

for d in sys.argv[1:] or SETS:
    for f in sorted(glob.glob(d + "/trials/proximity_*.json")):
        t = json.load(open(f))
        if not t["estimate_lost"]:
            continue
        s = t["series"]
        tt = np.array(s["t"])
        true, est = np.array(s["true_xy"]) * 1e3, np.array(s["est_xy"]) * 1e3
        i = min(int(np.searchsorted(tt, t["estimate_lost_at_s"])), len(tt) - 1)
        j = int(np.searchsorted(tt, tt[i] - 2.0))
        dt = max(tt[i] - tt[j], 1e-6)
        goal = np.array(t["goal_xy"]) * 1e3
        push = (goal - true[0]) / np.linalg.norm(goal - true[0])
        err = est[i] - true[i]
        k = t["task"]
        print(f"{t['seed']:5d} {k['shape']:8s} {k['mass_kg']:.2f} kg  lost at {tt[i]:5.1f} s for "
              f"{t['estimate_lost_duration_s']:5.1f} s  success {t['success']!s:5}  object "
              f"{np.linalg.norm(true[i] - true[j]) / dt:4.1f} mm/s  estimate "
              f"{np.linalg.norm(est[i] - est[j]) / dt:4.1f} mm/s  error ({err[0]:+5.1f}, "
              f"{err[1]:+5.1f}) mm  ahead {float(err @ push):+5.1f} mm  beams "
              f"{np.mean(s['beams_on_object'][j:i + 1]):.1f}  to go "
              f"{np.linalg.norm(goal - true[i]):5.1f} mm")
