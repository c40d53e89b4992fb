"""Unsuccessful trials whose object passed through the goal between two recorded samples.

Until commit 36ca12d the success test ran on the trial's 0.1 s samples only. An object whose x
(the success axis) is on one side of the goal's x at one sample and on the other side at the
next has passed through the goal's x in between, so under the paper's rule (and the per-step
test since then) that trial succeeded there. This lists such trials from the recorded series,
per result directory, and what each directory's success count would be.

    python docs/analysis/goal_crossings.py docs/results/eval_nominal docs/results/generalization

Only trials with success_axis "x" (or none recorded, the default task) are judged; a trial is
read from its first contact on.
"""

from __future__ import annotations

import glob
import json
import sys
from collections import Counter

import numpy as np


def goal_crossing(result: dict) -> float | None:
    """The sample time (s) after which an unsuccessful trial's object first crossed the goal's
    x, or None."""
    if result["success"] or result.get("success_axis", "x") != "x":
        return None
    contact = result.get("first_contact_time_s")
    if contact is None:
        return None
    s = result["series"]
    t = np.asarray(s["t"], float)
    dx = np.asarray(s["true_xy"], float)[:, 0] - result["goal_xy"][0]
    after = t >= contact
    sides = np.sign(dx)
    crossed = np.nonzero((sides[1:] != sides[:-1]) & after[1:])[0]
    return float(t[crossed[0]]) if crossed.size else None


def main(dirs: list[str]) -> None:
    for d in dirs:
        runs = [json.load(open(f)) for f in sorted(glob.glob(f"{d}/trials/*.json"))]
        success = Counter(r["sensing"] for r in runs if r["success"])
        total = Counter(r["sensing"] for r in runs)
        crossed = Counter()
        for r in runs:
            at = goal_crossing(r)
            if at is not None:
                crossed[r["sensing"]] += 1
                print(f"{d}: {r['sensing']} seed {r['seed']} passed the goal after {at:.1f} s")
        for mode in sorted(total):
            print(f"{d}: {mode} {success[mode]}/{total[mode]} recorded, "
                  f"{success[mode] + crossed[mode]}/{total[mode]} with the crossings")


if __name__ == "__main__":
    main(sys.argv[1:])
