"""Where an unsuccessful trial's failure came from, told apart from its recorded series.

- `no_contact`: the approach never touched the object;
- `estimate_lost`: over the trial's last `window_s` seconds the estimate was on average more
  than `lost_mm` from the ground truth (the controller steered by a wrong pose);
- `controller_stalled`: the estimate was good, and the object moved less than `stall_mm` over
  the last `stall_window_s` seconds (the controller kept working without moving it);
- `controller_overshoot`: a good estimate, and the object ended past the goal (beyond it in x,
  seen from the start; needs the result's `goal_xy`). With the success test at every
  simulator step an object cannot cross the goal in x without succeeding, so on the `x`
  success axis this names results recorded with the test on the 0.1 s samples only;
- `controller_other`: a good estimate and a moving object at the end (a slow approach that
  ran out of time, or a trial cut short by `--duration`).
Fiducial trials (ground truth plus noise) are never `estimate_lost`.

Apart from the cause, a trial's own `estimate_lost` flag (metrics.py: error above 10 mm for more
than 2 s at any time) also counts the trials that lost their estimate and still reached the goal,
which no failure cause shows: `outcome_texts` reports both.
"""

from __future__ import annotations

import numpy as np

from drake_hand.experiments.metrics import LOST_ERROR

CAUSES = ("success", "no_contact", "estimate_lost", "controller_overshoot",
          "controller_stalled", "controller_other")


def failure_cause(result: dict, lost_mm: float = LOST_ERROR * 1e3, window_s: float = 3.0,
                  stall_mm: float = 3.0, stall_window_s: float = 10.0) -> str:
    if result["success"]:
        return "success"
    if result.get("first_contact_time_s") is None:
        return "no_contact"
    s = result.get("series") or {}
    t = np.asarray(s.get("t", []), float)
    if t.size < 2:
        return "controller_other"
    true = np.asarray(s["true_xy"], float).reshape(-1, 2)
    est = np.asarray(s["est_xy"], float).reshape(-1, 2)
    end = t[-1]
    last = t >= end - window_s
    err_mm = np.linalg.norm(est[last] - true[last], axis=1).mean() * 1e3
    if result.get("sensing") != "fiducial" and err_mm > lost_mm:
        return "estimate_lost"
    goal = result.get("goal_xy")
    if goal is not None:
        side = np.sign(true[0, 0] - goal[0])  # the start's side of the goal, in x
        if side != 0 and np.sign(true[-1, 0] - goal[0]) == -side:
            return "controller_overshoot"
    start = np.searchsorted(t, end - stall_window_s)
    moved_mm = np.linalg.norm(true[-1] - true[start]) * 1e3
    if end - t[start] >= 0.9 * stall_window_s and moved_mm < stall_mm:
        return "controller_stalled"
    return "controller_other"


def failure_counts(results, group_key: str = "sensing") -> dict:
    """{group: {cause: count}} over the results (every cause listed, zeros included)."""
    out: dict = {}
    for r in results:
        row = out.setdefault(r[group_key], {c: 0 for c in CAUSES})
        row[failure_cause(r)] += 1
    return out


def lost_counts(results, group_key: str = "sensing") -> dict:
    """{group: (trials whose `estimate_lost` flag is set, of them the successful ones)}."""
    out: dict = {}
    for r in results:
        lost, won = out.get(r[group_key], (0, 0))
        hit = bool(r.get("estimate_lost"))
        out[r[group_key]] = (lost + hit, won + (hit and bool(r["success"])))
    return out


def outcome_texts(results, group_key: str = "sensing", counts: dict | None = None) -> dict:
    """{group: its failure causes, and how many trials lost the estimate for a while and how
    many of those still succeeded}, e.g. {"proximity": "success 29, controller_stalled 1;
    estimate lost in 3 of 30 (3 of them reached the goal)"}. `counts`: the results'
    `failure_counts`, when the caller has them."""
    lost = lost_counts(results, group_key)
    out = {}
    for group, row in (counts or failure_counts(results, group_key)).items():
        text = ", ".join(f"{c} {n}" for c, n in row.items() if n)
        n_lost, n_won = lost[group]
        if n_lost:
            text += f"; estimate lost in {n_lost} of {sum(row.values())}"
            text += f" ({n_won} of them reached the goal)" if n_won else ""
        out[group] = text
    return out
