"""Spearman correlation of each proximity trial's average pose error with each world field drawn
for it (realistic world), on two seed sets separately: a factor that drives the error should
show in both.

    python docs/analysis/realistic_world_draws.py
"""

import glob
import json

import numpy as np
from scipy.stats import spearmanr

SETS = {"evaluation 10000-10029": "docs/results/eval_similar/realistic/trials/proximity_*.json",
        "tuning 0-14": "docs/results/similar_contact/real_tune_similar/trials/proximity_*.json"}


def main() -> None:
    for name, pattern in SETS.items():
        trials = [json.load(open(f)) for f in sorted(glob.glob(pattern))]
        pe = np.array([t["avg_pose_error_mm"] for t in trials])
        print(f"{name}: {len(trials)} trials")
        for field, v in trials[0]["world"].items():
            if isinstance(v, list):  # per sensor: the mean magnitude
                x = np.array([np.mean(np.abs(t["world"][field])) for t in trials])
                field += " (mean |.|)"
            else:
                x = np.array([t["world"][field] for t in trials])
            r, p = spearmanr(x, pe)
            print(f"  {field:32s} rho {r:+.2f}  p {p:.3f}")


if __name__ == "__main__":
    main()
