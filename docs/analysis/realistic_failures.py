"""Which realistic-world draws fail, read from the trial files on record (no run).

    python docs/analysis/realistic_failures.py

Pools the default design's realistic-world proximity trials (tuning seeds 0-79 and the four
evaluation sets), splits the failures into "did not start" (the object ends more than 60 mm
from the goal, of the 90 mm it had to travel) and the rest, and compares each drawn world field
of the non-starters with the successes (Mann-Whitney U), tuning and evaluation seeds apart.
"""

import glob
import json
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

ROOT = Path(__file__).resolve().parents[2] / "docs" / "results"
SETS = {
    "tuning": ["noise_floor/real_base", "still_noise/real_base_20_39", "spread_cap/real_base_40_79"],
    "evaluation": ["eval_realistic", "realistic_replication/second_set", "spread_cap/eval_real_base",
                   "fourth_set/eval_real_base"],
}
G = 9.81

for name, dirs in SETS.items():
    trials = [json.load(open(f)) for d in dirs
              for f in sorted(glob.glob(str(ROOT / d / "trials" / "proximity_*.json")))]
    stuck = [t for t in trials if not t["success"] and t["final_horizontal_error_mm"] > 60]
    other = [t for t in trials if not t["success"] and t["final_horizontal_error_mm"] <= 60]
    ok = [t for t in trials if t["success"]]
    print(f"{name}: {len(trials)} trials, {len(ok)} successes, {len(stuck)} did not start, "
          f"{len(other)} other failures")
    for t in stuck:
        w = t["world"]
        print(f"  seed {t['seed']}: {t['final_horizontal_error_mm']:.1f} mm from the goal, table "
              f"friction {w['table_friction']:.2f}, mass {w['object_mass']:.3f} kg, friction load "
              f"{w['table_friction'] * w['object_mass'] * G:.2f} N, pad friction "
              f"{w['pad_friction']:.2f}, servo current {w['servo_current_limit']:.3f} A")
    if not stuck:
        continue
    fields = [k for k, v in trials[0]["world"].items() if isinstance(v, (int, float))]
    load = lambda t: t["world"]["table_friction"] * t["world"]["object_mass"] * G  # noqa: E731
    for k, f in [(k, (lambda t, k=k: t["world"][k])) for k in fields] + [("friction load (N)", load)]:
        a, b = [f(t) for t in stuck], [f(t) for t in ok]
        print(f"  {k:24s} did not start: median {np.median(a):.3f}; successes {np.median(b):.3f} "
              f"(range {min(b):.3f}-{max(b):.3f}); Mann-Whitney p = {mannwhitneyu(a, b).pvalue:.2g}")
    heavy = [t for t in trials if load(t) >= min(load(s) for s in stuck)]
    print(f"  of the {len(heavy)} trials with a friction load at least the non-starters' lowest "
          f"({min(load(s) for s in stuck):.2f} N), {sum(t['success'] for t in heavy)} succeeded")
