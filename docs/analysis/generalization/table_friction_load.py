"""Which generalization tasks fail: success against the object's table-friction load.

For each trial file of a `drake-hand generalize` run, the friction the table puts on the object
in the simulated world, mu_table * m * g (N, the world's drawn table friction and mass, not the
models'), and the task's nominal values; then a Mann-Whitney U test of the load between the
successful and the failed trials, and the success rate below and above the nominal task's load
(the default scenario: 0.3 * 0.15 kg * g = 0.44 N) times 1.25.

    python docs/analysis/generalization/table_friction_load.py docs/results/generalization
"""

import json
import sys
from pathlib import Path

from scipy.stats import mannwhitneyu

G = 9.81
NOMINAL_LOAD_N = 0.3 * 0.15 * G


def main(run_dir: str) -> None:
    rows = []
    for f in sorted(Path(run_dir, "trials").glob("*.json")):
        d = json.loads(f.read_text())
        w, t = d["world"], d["task"]
        rows.append(dict(seed=d["seed"], success=d["success"], shape=t["shape"],
                         size_mm=t["size_m"][0] * 1e3, mass=w["object_mass"],
                         mu=w["table_friction"], load=w["table_friction"] * w["object_mass"] * G,
                         goal_mm=d["final_goal_distance_mm"]))
    rows.sort(key=lambda r: r["load"])
    print("seed   shape    size  mass(kg)  mu_table  load(N)  success  goal dist.(mm)")
    for r in rows:
        print(f"{r['seed']:5d}  {r['shape']:8s} {r['size_mm']:4.0f}  {r['mass']:.3f}     "
              f"{r['mu']:.2f}      {r['load']:.2f}     {str(r['success']):5s}  {r['goal_mm']:6.1f}")
    ok = [r["load"] for r in rows if r["success"]]
    bad = [r["load"] for r in rows if not r["success"]]
    if ok and bad:
        p = mannwhitneyu(ok, bad, alternative="two-sided").pvalue
        print(f"table-friction load, successful {len(ok)}: median {sorted(ok)[len(ok) // 2]:.2f} N;"
              f" failed {len(bad)}: median {sorted(bad)[len(bad) // 2]:.2f} N; Mann-Whitney p = {p:.3g}")
    cut = 1.25 * NOMINAL_LOAD_N
    lo = [r for r in rows if r["load"] <= cut]
    hi = [r for r in rows if r["load"] > cut]
    for name, part in ((f"load <= {cut:.2f} N", lo), (f"load > {cut:.2f} N", hi)):
        print(f"{name}: {sum(r['success'] for r in part)}/{len(part)} successful")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/results/generalization")
