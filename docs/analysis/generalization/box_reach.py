"""Do the boxes that the far finger can reach only as a hook at its joint limits fail more?

For every box trial of one or more `drake-hand generalize` runs (pooled): the seed's task
redrawn (`draw_task`, the same draw as the trial's), its preset grasp, whether the far
finger's (the one behind the start, which pushes toward the goal) middle and distal joints are
both within 0.02 rad of their limit (a hook at the limits: docs/analysis/box_stall/README.md
found no approach path from which such a grasp is reached without the pad passing 14-16 mm
into the box), and the approach's deepest finger-box overlap (today's stage order). Then the
success rate per class with Fisher's exact test, Mann-Whitney U of the overlap and of the
table-friction load between successful and failed boxes. Reads trial files only; no trial runs.

    python docs/analysis/generalization/box_reach.py \
        docs/results/step_success/generalization \
        docs/results/realistic_replication/generalization_second_set \
        docs/results/generalization_third_set/third_set \
        docs/results/generalization_fourth_set/fourth_set \
        docs/results/servo_current/eval_gen_base
"""

import sys

import numpy as np
from scipy.stats import fisher_exact

from drake_hand.experiments.generalization import GeneralizationRanges, draw_task
from drake_hand.hand.grasp import JOINT_UPPER_LIMIT, approach_overlaps, approach_stages, preset_grasp
from drake_hand.scenario import load_scenario
from table_friction_load import _mwu, load_rows  # this folder's script: the trials' rows

AT_LIMIT = 0.02  # rad


def main(run_dirs):
    base = load_scenario("diagrams/realistic.yaml")
    rows = [r for r in load_rows(run_dirs) if r["shape"] == "box"]
    for r in rows:
        sc, task = draw_task(base, GeneralizationRanges(), r["seed"])
        far_face_mm = (abs(task["start_xy"][0]) + task["size_m"][0] / 2) * 1e3
        assert task["shape"] == "box" and np.isclose(far_face_mm, r["far_face_mm"]), r["seed"]
        q = preset_grasp(sc)
        far = 0 if task["start_xy"][0] < 0 else 3  # the left finger pushes toward +x
        r["hook"] = bool(np.all(q[far + 1: far + 3] >= JOINT_UPPER_LIMIT - AT_LIMIT))
        (deepest,) = approach_overlaps(sc, [approach_stages(q)])
        r["deepest_mm"] = deepest * 1e3
        print(f"seed {r['seed']}: {'success' if r['success'] else 'failed '}  hook at the "
              f"limits {'yes' if r['hook'] else 'no '}  deepest overlap {r['deepest_mm']:5.1f} mm"
              f"  load {r['load']:.2f} N{'  (estimate lost)' if r['lost'] else ''}",
              flush=True)
    ok = np.array([r["success"] for r in rows])
    hook = np.array([r["hook"] for r in rows])
    table = [[int((ok & hook).sum()), int((~ok & hook).sum())],
             [int((ok & ~hook).sum()), int((~ok & ~hook).sum())]]
    print(f"\n{len(rows)} boxes: hook at the limits {table[0][0]}/{sum(table[0])} successful, "
          f"otherwise {table[1][0]}/{sum(table[1])}; Fisher's exact p = "
          f"{fisher_exact(table).pvalue:.2g}")
    for key in ("deepest_mm", "load"):
        print(_mwu(rows, key))
    for cls in (True, False):
        sub = [r for r in rows if r["hook"] == cls]
        lo = [r for r in sub if r["load"] < 0.5]
        print(f"hook {'at' if cls else 'short of'} the limits: load < 0.5 N "
              f"{sum(r['success'] for r in lo)}/{len(lo)}, >= 0.5 N "
              f"{sum(r['success'] for r in sub if r['load'] >= 0.5)}/{len(sub) - len(lo)}")


if __name__ == "__main__":
    main(sys.argv[1:])
