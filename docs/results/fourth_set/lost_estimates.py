"""The fourth nominal set's lost estimates, read from the trial files (lost_estimates.md).

    python docs/results/fourth_set/lost_estimates.py
"""

import glob
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent

for f in sorted(glob.glob(str(HERE / "eval_nom_base/trials/*.json"))):
    d = json.load(open(f))
    if not d["estimate_lost"]:
        continue
    s = d["series"]
    t, true, est = np.array(s["t"]), np.array(s["true_xy"]), np.array(s["est_xy"])
    spread, beams, q = np.array(s["est_std"]), np.array(s["beams_on_object"]), np.array(s["joint_position"])
    lost, until = d["estimate_lost_at_s"], d["estimate_lost_at_s"] + d["estimate_lost_duration_s"]
    i0, i1 = np.searchsorted(t, lost - 4.0), np.searchsorted(t, until)  # 4 s before, to the end
    still = np.abs(np.diff(q[i0:i1], axis=0)).max(axis=1) <= 1e-3
    err = np.linalg.norm(true - est, axis=1)
    print(f"seed {d['seed']}: object at {np.round(1e3 * true[i1 - 1], 1)} mm at {t[i1 - 1]:.1f} s "
          f"(moved {1e3 * np.linalg.norm(true[i1 - 1] - true[i0]):.1f} mm since {t[i0]:.1f} s); "
          f"last beam on the object {t[np.flatnonzero(beams[:i1] > 0)[-1]]:.1f} s; lost at "
          f"{lost:.1f} s for {until - lost:.1f} s; mean's x run {1e3 * (est[i1 - 1, 0] - est[i0, 0]):+.1f} mm; "
          f"x spread {1e3 * spread[i0, 0]:.1f} -> max {1e3 * spread[i0:i1, 0].max():.1f} mm; "
          f"no joint moving at {100 * still.mean():.0f} % of the samples; success {d['success']} "
          f"at {d['first_contact_time_s'] + d['execution_time_s']:.1f} s, final error {1e3 * err[-1]:.1f} mm")
