"""Where the estimate is, relative to the object, when a trial ends at the goal: the nominal
filter's estimate trails the object along the push (x), the calibrated one does not
(docs/realistic_world.md, "Mounting errors"). For each experiment directory given (default: the
realistic runs with and without the sweep calibration, with and without beam tilts), over its
successful proximity trials: the median of (estimate - object) along x and y at the end, and of
the estimate's distance from the goal along x then (the controller steers by the estimate; the
success test reads the object), and the median time from first contact to the goal.

    python docs/analysis/estimate_bias_at_goal.py [DIR ...]
"""

import glob
import json
import sys

import numpy as np

DEFAULT_DIRS = ("docs/results/step_success/three_modes_realistic",
                "docs/results/oracle_calibration/real_eval_sweep",
                "docs/results/unmodeled_mounting/real_eval",
                "docs/results/unmodeled_mounting/real_eval_sweep")


def main() -> None:
    for d in sys.argv[1:] or DEFAULT_DIRS:
        rows = []
        for path in sorted(glob.glob(f"{d}/trials/proximity_*.json")):
            t = json.load(open(path))
            if not t["success"]:
                continue
            s = t["series"]
            true, est = np.array(s["true_xy"])[-1], np.array(s["est_xy"])[-1]
            goal = np.asarray(t["goal_xy"], float)
            rows.append([*(est - true) * 1e3, (goal[0] - est[0]) * 1e3,
                         t["execution_time_s"]])
        r = np.array(rows)
        print(f"{d}: {len(r)} successful; estimate - object at the end: x {np.median(r[:, 0]):+.2f}, "
              f"y {np.median(r[:, 1]):+.2f} mm; the estimate short of the goal along x "
              f"{np.median(r[:, 2]):.2f} mm; time to the goal {np.median(r[:, 3]):.1f} s (medians)")


if __name__ == "__main__":
    main()
