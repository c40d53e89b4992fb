"""Seed-major closed-loop comparison (issue 11): for each seed, one proximity trial per design.

    python docs/results/issue11_closed_loop/run_cmp.py planar_d10,prev_fast 0,1,2,3,4,5,6,7,8,9

reads NAME.yaml beside this script and writes NAME_SS.json (the trial result without its time
series) beside it, skipping results that exist. new_00.json came from `drake-hand trial --seed 0`
with the 60 s timeout (it succeeded at 26 s, so the 30 s cut would not have changed it)."""
import json, sys, time
from pathlib import Path
from drake_hand.scenario import load_scenario
from drake_hand.experiments.trial import run_trial
variants = sys.argv[1].split(",")
seeds = [int(x) for x in sys.argv[2].split(",")]
out = Path(__file__).resolve().parent
for seed in seeds:
    for v in variants:
        f = out / f"{v}_{seed:02d}.json"
        if f.exists():
            continue
        s = load_scenario(out / f"{v}.yaml")
        s.estimator.sensing = "proximity"
        r = run_trial(s, seed=seed, progress=False)
        r.pop("series", None)
        f.write_text(json.dumps(r, default=float))
        print(v, seed, r["success"], r.get("avg_pose_error_mm"), r.get("execution_time_s"), r.get("decision_ms_median"), round(r["wall_time_s"]), flush=True)
