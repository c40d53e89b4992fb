"""Does the filter's spread cover its error? `experiments.metrics.estimate_consistency` over
recorded trial files (no run): per trial the error-to-spread median over the manipulation
(0.83 for a consistent estimate), the share of samples outside the estimate's 99 % ellipse
(1 % when consistent) and the ratio at first contact; printed per group as medians over the
trials. Run from the repository root:

    python docs/analysis/estimate_consistency.py NAME=DIR[,DIR...] [NAME=DIR ...] [--sensing=M]
"""
import glob
import json
import sys

import numpy as np

from drake_hand.experiments.metrics import estimate_consistency

args = [a for a in sys.argv[1:] if not a.startswith("--sensing")]
sensing = next((a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--sensing=")),
               "proximity")
print(f"{sensing}: group, trials, error/spread median (trials' medians: median [IQR]), share "
      f"outside the 99 % ellipse (median [IQR]), error/spread at first contact (median)")
for arg in args:
    name, dirs = arg.split("=", 1)
    rows = []
    for d in dirs.split(","):
        for f in sorted(glob.glob(f"{d}/trials/{sensing}_*.json")):
            r = json.load(open(f))
            s = r["series"]
            rows.append(estimate_consistency(s["t"], s["true_xy"], s["est_xy"], s["est_std"],
                                             r["first_contact_time_s"]))
    rows = [r for r in rows if r["error_to_spread_median"] is not None]
    ratio = np.array([r["error_to_spread_median"] for r in rows])
    out = np.array([r["error_outside_99_fraction"] for r in rows])
    contact = np.array([r["error_to_spread_at_contact"] for r in rows])
    q = lambda v: f"{np.median(v):.2f} [{np.percentile(v, 25):.2f}, {np.percentile(v, 75):.2f}]"  # noqa: E731
    print(f"{name}: {len(rows)}, {q(ratio)}, {q(out)}, {np.median(contact):.1f}")
