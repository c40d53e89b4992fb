"""A generalization tuning seed's trial with one change, to test a cause of the box stall:
`clear=MM` moves the start MM farther from the palm plate, `table_friction=MU` fixes the
world's object-table friction (the other world draws unchanged), `old_grasp=FILE` runs
`preset_grasp` from FILE (e.g. `git show HEAD~1:drake_hand/hand/grasp.py`).

    python docs/analysis/box_stall/variant_trial.py SEED DURATION [clear=10] [table_friction=0.25]
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, GeneralizationRanges
from drake_hand.experiments.trial import run_trial

seed = int(sys.argv[1]); duration = float(sys.argv[2])
over = dict(a.split("=") for a in sys.argv[3:])
assert seed < 10000
s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
s.estimator.sensing = "proximity"
if "clear" in over:
    s.object.initial_xy = [s.object.initial_xy[0], s.object.initial_xy[1] + float(over["clear"]) / 1e3]
if "table_friction" in over:
    s.world.table_friction = float(over["table_friction"])
if "old_grasp" in over:  # the preset grasp before the own-side term (the file given)
    import importlib.util
    import drake_hand.hand.grasp as grasp
    spec = importlib.util.spec_from_file_location("old_grasp", over["old_grasp"])
    old = importlib.util.module_from_spec(spec); spec.loader.exec_module(old)
    grasp.preset_grasp.__code__ = old.preset_grasp.__code__
r = run_trial(s, progress=False, seed=seed, max_time=duration)
xy = np.asarray(r["series"]["true_xy"])
print(json.dumps({"seed": seed, "variant": over, "success": r["success"],
                  "execution_time_s": r["execution_time_s"],
                  "final_goal_distance_mm": r["final_goal_distance_mm"],
                  "first_contact_time_s": r["first_contact_time_s"],
                  "moved_mm": float(np.linalg.norm(xy[-1] - xy[0]) * 1e3),
                  "table_friction": r["world"]["table_friction"]}), flush=True)
