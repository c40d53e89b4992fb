"""Where two arms' pose errors differ. Paired over a common window: per seed, the mean planar
error (mm) from first contact over the shorter of the two arms' trials (the paper's average
runs to each trial's own end, so an arm whose trials end sooner weighs the pushes, where the
estimate trails, more). Per arm, the median over trials of: the mean error at the samples after
contact at which a joint moved by more than 2 mrad since the last sample (0.1 s) and at the
others, and the median x error (estimate - truth, mm).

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


def phases(r):
    s = r["series"]
    t = np.asarray(s["t"])
    q = np.asarray(s["joint_position"])
    est, true = np.asarray(s["est_xy"])[:, :2], np.asarray(s["true_xy"])[:, :2]
    e = np.linalg.norm(est - true, axis=1) * 1e3
    moved = np.r_[False, np.max(np.abs(np.diff(q, axis=0)), axis=1) > 2e-3]
    after = t >= r["first_contact_time_s"]
    pick = lambda m: e[m].mean() if m.any() else np.nan  # noqa: E731
    return (pick(after & moved), pick(after & ~moved),
            np.median((est[after, 0] - true[after, 0]) * 1e3))


for name, arm in (("A", a), ("B", b)):
    v = np.nanmedian([phases(r) for r in arm.values()], axis=0)
    print(f"{name}: error while a joint moves {v[0]:.2f} mm, while none does {v[1]:.2f} mm, "
          f"x error {v[2]:+.2f} mm (medians over the trials)")
print(f"common window, n = {len(da)}: median A {np.median(da):.2f}, B {np.median(db):.2f} mm, "
      f"median B - A {np.median(db - da):+.2f} mm, Wilcoxon p = {wilcoxon(da, db).pvalue:.3g}")
