"""The pose error of two arms' trials over the same windows after first contact, paired by seed
(reads the trial files, no run): the trial's average runs from first contact to its end, so an
arm whose trials end sooner weighs the early error more. Usage:

    python docs/results/slow_close/pose_error_windows.py OFF_DIR ON_DIR
"""
import sys

import numpy as np
from scipy import stats

from drake_hand.experiments.paired import load_trials


def window_error(d, lo, hi):
    s = d["series"]
    t = np.array(s["t"]) - d["first_contact_time_s"]
    e = np.linalg.norm(np.array(s["est_xy"]) - np.array(s["true_xy"]), axis=1) * 1e3
    k = (t >= lo) & (t < hi)
    return float(np.mean(e[k])) if k.any() and t[-1] >= hi - 1e-9 else None


a, b = (load_trials(d, "proximity") for d in sys.argv[1:3])
for lo, hi in ((0.0, 1.0), (1.0, 3.0), (0.0, 3.0)):
    for shape in ("cylinder", "box"):
        pairs = [(window_error(a[k], lo, hi), window_error(b[k], lo, hi)) for k in sorted(a)
                 if k in b and a[k]["task"]["shape"] == shape]
        pairs = [p for p in pairs if None not in p]
        if len(pairs) < 2:
            continue
        x, y = np.array(pairs).T
        p = stats.wilcoxon(y - x).pvalue if np.any(y != x) else 1.0
        print(f"{shape:8s} {lo:.0f}-{hi:.0f} s after contact (n = {len(x)}): off {np.median(x):.2f}, "
              f"on {np.median(y):.2f} mm (median), on - off {np.median(y - x):+.2f} mm, "
              f"Wilcoxon p = {p:.2g}")
