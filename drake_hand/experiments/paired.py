"""Two experiments compared seed by seed (`drake-hand compare A B`).

Each argument is an experiment's `--out` directory (`experiment` or `generalize`); trials of one
sensing mode that both ran (same seed) form the pairs, or of A's mode against B's
(`sensing_b`: two modes on the same tasks and worlds, e.g. fiducial against proximity, from one
directory or two). Trials are chaotic, so a design comparison rests on paired tests over many
seeds:

- success: counts, and McNemar's exact test on the discordant pairs (seeds where exactly one
  side succeeded; `scipy.stats.binomtest` with p = 1/2, two-sided);
- average pose error (none in fiducial mode) and final goal distance over all pairs, execution
  time over the pairs in which both succeeded: the Wilcoxon signed-rank test
  (`scipy.stats.wilcoxon`, two-sided);
- per side: where the failures came from (`failures.failure_cause`), trials whose estimate was
  lost, and the estimator's beams on the object during manipulation.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy import stats

from drake_hand.experiments.failures import failure_cause


def load_trials(directory, sensing: str) -> dict:
    """{seed: trial result} of one sensing mode in an experiment's trials/ folder."""
    out = {}
    for f in sorted(Path(directory, "trials").glob("*.json")):
        r = json.loads(f.read_text())
        if r.get("sensing") == sensing:
            out[int(r["seed"])] = r
    return out


def _beams(r) -> float | None:
    s = r.get("series", {})
    b = [v for v, ph in zip(s.get("beams_on_object", []), s.get("phase", []))
         if ph and v >= 0]  # the series' phase: 1 during manipulation
    return float(np.mean(b)) if b else None


def _wilcoxon(a, b, name: str) -> dict:
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = {"n": int(len(a)), "a_median": float(np.median(a)) if len(a) else None,
           "b_median": float(np.median(b)) if len(b) else None}
    if len(a) >= 2 and np.any(a != b):
        w = stats.wilcoxon(a, b, alternative="two-sided")
        out.update({"p": float(w.pvalue), "statistic": float(w.statistic),
                    f"median_difference_{name}_b_minus_a": float(np.median(b - a)),
                    "b_lower_in": int(np.sum(b < a))})
    return out


def paired_trials(dir_a, dir_b, sensing: str = "proximity", sensing_b: str | None = None) -> dict:
    """The comparison described in the module docstring, as a JSON-ready dict: A's trials of
    `sensing` against B's of `sensing_b` (default: the same mode)."""
    sensing_b = sensing_b or sensing
    a, b = load_trials(dir_a, sensing), load_trials(dir_b, sensing_b)
    seeds = sorted(set(a) & set(b))

    def side(runs) -> dict:
        per_seed = {int(k): {"success": bool(runs[k]["success"]),
                             "avg_pose_error_mm": runs[k]["avg_pose_error_mm"],
                             "final_goal_distance_mm": runs[k]["final_goal_distance_mm"],
                             "execution_time_s": runs[k].get("execution_time_s"),
                             "cause": failure_cause(runs[k]),
                             "beams_on_object_mean": _beams(runs[k])} for k in seeds}
        rows = per_seed.values()
        beams = [r["beams_on_object_mean"] for r in rows if r["beams_on_object_mean"] is not None]
        causes: dict = {}
        for r in rows:
            causes[r["cause"]] = causes.get(r["cause"], 0) + 1
        errs = [r["avg_pose_error_mm"] for r in rows if r["avg_pose_error_mm"] is not None]
        return {
            "successes": int(sum(r["success"] for r in rows)),
            "estimate_lost": int(sum(bool(runs[k].get("estimate_lost")) for k in seeds)),
            "causes": causes,
            "avg_pose_error_mm_mean": float(np.mean(errs)) if errs else None,
            "avg_pose_error_mm_median": float(np.median(errs)) if errs else None,
            "beams_on_object_mean": float(np.mean(beams)) if beams else None,
            "per_seed": per_seed,
        }

    out = {"a": str(dir_a), "b": str(dir_b), "sensing": sensing, "sensing_b": sensing_b,
           "seeds": seeds,
           "a_side": side(a), "b_side": side(b)}
    only_a = sum(bool(a[k]["success"]) and not b[k]["success"] for k in seeds)
    only_b = sum(bool(b[k]["success"]) and not a[k]["success"] for k in seeds)
    mc = {"only_a_succeeded": int(only_a), "only_b_succeeded": int(only_b)}
    if only_a + only_b:
        mc["p"] = float(stats.binomtest(only_a, only_a + only_b, 0.5).pvalue)
    out["mcnemar_exact"] = mc
    estimated = [k for k in seeds if a[k]["avg_pose_error_mm"] is not None
                 and b[k]["avg_pose_error_mm"] is not None]  # none in fiducial mode
    out["wilcoxon"] = _wilcoxon([a[k]["avg_pose_error_mm"] for k in estimated],
                                [b[k]["avg_pose_error_mm"] for k in estimated], "mm")
    out["goal_distance"] = _wilcoxon([a[k]["final_goal_distance_mm"] for k in seeds],
                                     [b[k]["final_goal_distance_mm"] for k in seeds], "mm")
    both = [k for k in seeds if a[k]["success"] and b[k]["success"]]
    out["execution_time_both_successful"] = _wilcoxon(
        [a[k]["execution_time_s"] for k in both], [b[k]["execution_time_s"] for k in both], "s")
    return out


def summary_lines(r: dict) -> list[str]:
    """The comparison in a few printed lines."""
    n = len(r["seeds"])
    lines = []
    for key, label in (("a_side", "A"), ("b_side", "B")):
        v = r[key]
        beams = v["beams_on_object_mean"]
        err = v["avg_pose_error_mm_mean"]
        failures = ", ".join(f"{c} {k}" for c, k in sorted(v["causes"].items())
                             if c != "success") or "none"
        mode = r["sensing"] if label == "A" else r.get("sensing_b", r["sensing"])
        lines.append(f"{label} {r[key[0]]} ({mode}): {v['successes']}/{n} successes "
                     f"(failures: {failures}),"
                     f" pose error mean {'n/a' if err is None else f'{err:.2f} mm'}, estimate "
                     f"lost in {v['estimate_lost']}, beams on the object "
                     f"{'n/a' if beams is None else f'{beams:.2f}'} of 8")
    mc = r["mcnemar_exact"]
    lines.append(f"success, McNemar exact: only A {mc['only_a_succeeded']}, only B "
                 f"{mc['only_b_succeeded']}, p = {mc.get('p', 1.0):.3g}")
    for key, label, unit in (("wilcoxon", "pose error", "mm"),
                             ("goal_distance", "final goal distance", "mm"),
                             ("execution_time_both_successful", "execution time (both succeeded)",
                              "s")):
        w = r[key]
        if "p" in w:
            diff = w[f"median_difference_{unit}_b_minus_a"]
            lines.append(f"{label}, Wilcoxon signed-rank (n = {w['n']}): median A "
                         f"{w['a_median']:.2f}, B {w['b_median']:.2f} {unit}, median B - A "
                         f"{diff:+.2f} {unit}, p = {w['p']:.3g}")
    return lines
