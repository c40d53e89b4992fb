"""Paired pose error over a common window: per seed, the mean planar error (mm) from first
contact over the shorter of the two arms' trials (the paper's average runs to each trial's own
end, so an arm whose trials end sooner weighs the pushes, where the estimate trails, more).

    python docs/results/still_contact/common_window.py DIR_A DIR_B
"""
import glob
import json
import sys

import numpy as np
from scipy.stats import wilcoxon


def load(d):
    out = {}
    for f in glob.glob(f"{d}/trials/proximity_*.json"):
        r = json.load(open(f))
        out[r["seed"]] = r
    return out


def errors(r):
    s = r["series"]
    t = np.asarray(s["t"])
    e = np.linalg.norm(np.asarray(s["est_xy"])[:, :2] - np.asarray(s["true_xy"])[:, :2], axis=1)
    return t - r["first_contact_time_s"], e * 1e3


a, b = load(sys.argv[1]), load(sys.argv[2])
da, db = [], []
for seed in sorted(set(a) & set(b)):
    (ta, ea), (tb, eb) = errors(a[seed]), errors(b[seed])
    end = min(ta[-1], tb[-1])
    da.append(ea[(ta >= 0) & (ta <= end)].mean())
    db.append(eb[(tb >= 0) & (tb <= end)].mean())
da, db = np.array(da), np.array(db)
print(f"n = {len(da)}: median A {np.median(da):.2f}, B {np.median(db):.2f} mm, "
      f"median B - A {np.median(db - da):+.2f} mm, Wilcoxon p = {wilcoxon(da, db).pvalue:.3g}")
