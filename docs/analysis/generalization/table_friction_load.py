"""Which generalization tasks fail: success against the object's table-friction load.

For each trial file of one or more `drake-hand generalize` runs (pooled), the friction the table
puts on the object in the simulated world, mu_table * m * g (N, the world's drawn table friction
and mass, not the models'), and the task's nominal values; then a Mann-Whitney U test of the
load between the successful and the failed trials, and the success rate below and above the
nominal task's load (the default scenario: 0.3 * 0.15 kg * g = 0.44 N) times 1.25. With
`--by-shape`, the same per shape, the rates in load bins, and the other drawn values (start
clearance from the palm plate, the far face's |x|, mass, table and pad friction, servo current)
tested the same way.

    python docs/analysis/generalization/table_friction_load.py docs/results/generalization
    python docs/analysis/generalization/table_friction_load.py --by-shape \
        docs/results/step_success/generalization \
        docs/results/realistic_replication/generalization_second_set \
        docs/results/generalization_third_set/third_set \
        docs/results/generalization_fourth_set/fourth_set
"""

import json
import sys
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

G = 9.81
NOMINAL_LOAD_N = 0.3 * 0.15 * G
LOAD_BINS_N = (0.0, 0.5, 0.7, 0.9, np.inf)


def load_rows(run_dirs) -> list[dict]:
    rows = []
    for run_dir in run_dirs:
        for f in sorted(Path(run_dir, "trials").glob("*.json")):
            d = json.loads(f.read_text())
            w, t = d["world"], d["task"]
            half = t["size_m"][0] / 2 if t["shape"] == "box" else t["size_m"][0]
            rows.append(dict(seed=d["seed"], success=d["success"], shape=t["shape"],
                             lost=d.get("estimate_lost", False),
                             size_mm=t["size_m"][0] * 1e3, mass=w["object_mass"],
                             mu=w["table_friction"], pad=w["pad_friction"],
                             current=w["servo_current_limit"],
                             load=w["table_friction"] * w["object_mass"] * G,
                             clearance_mm=(t["start_xy"][1] - half) * 1e3,
                             far_face_mm=(abs(t["start_xy"][0]) + half) * 1e3,
                             goal_mm=d["final_goal_distance_mm"]))
    return rows


def _mwu(rows, key) -> str:
    ok = [r[key] for r in rows if r["success"]]
    bad = [r[key] for r in rows if not r["success"]]
    if not ok or not bad:
        return f"{key}: all {'successful' if ok else 'failed'}"
    p = mannwhitneyu(ok, bad, alternative="two-sided").pvalue
    return (f"{key}: successful {len(ok)} median {np.median(ok):.3g}, failed {len(bad)} median "
            f"{np.median(bad):.3g}; Mann-Whitney p = {p:.2g}")


def by_shape(rows) -> None:
    for shape in sorted({r["shape"] for r in rows}):
        part = [r for r in rows if r["shape"] == shape]
        print(f"{shape}: {sum(r['success'] for r in part)}/{len(part)} successful, "
              f"{sum(r['lost'] for r in part)} estimates lost")
        for lo, hi in zip(LOAD_BINS_N[:-1], LOAD_BINS_N[1:]):
            b = [r for r in part if lo <= r["load"] < hi]
            print(f"  load [{lo:.1f}, {hi:.1f}) N: {sum(r['success'] for r in b)}/{len(b)} "
                  f"successful, {sum(r['lost'] for r in b)} lost")
        for key in ("load", "mu", "mass", "clearance_mm", "far_face_mm", "pad", "current"):
            print("  " + _mwu(part, key))


def main(run_dirs, shapes: bool = False) -> None:
    rows = sorted(load_rows(run_dirs), key=lambda r: r["load"])
    if shapes:
        by_shape(rows)
        return
    print("seed   shape    size  mass(kg)  mu_table  load(N)  success  goal dist.(mm)")
    for r in rows:
        print(f"{r['seed']:5d}  {r['shape']:8s} {r['size_mm']:4.0f}  {r['mass']:.3f}     "
              f"{r['mu']:.2f}      {r['load']:.2f}     {str(r['success']):5s}  {r['goal_mm']:6.1f}")
    print("table-friction load, " + _mwu(rows, "load").removeprefix("load: "))
    cut = 1.25 * NOMINAL_LOAD_N
    lo = [r for r in rows if r["load"] <= cut]
    hi = [r for r in rows if r["load"] > cut]
    for name, part in ((f"load <= {cut:.2f} N", lo), (f"load > {cut:.2f} N", hi)):
        print(f"{name}: {sum(r['success'] for r in part)}/{len(part)} successful")


if __name__ == "__main__":
    args = sys.argv[1:]
    main([a for a in args if a != "--by-shape"] or ["docs/results/generalization"],
         shapes="--by-shape" in args)
