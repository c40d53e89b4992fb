"""Today's approach (distal, middle, proximal) against over-curl (the distal joints to their
limit first, then middle, distal back to the grasp, proximal) for every box or cylinder start of
the generalization tuning seeds: the deepest finger-object overlap along each
(`drake_hand.hand.grasp.approach_overlaps`, both fingers moving as in the controller's stages).

    python docs/analysis/box_stall/overcurl_sweep.py 0:100 [box|cylinder]
"""
import sys

import numpy as np

from drake_hand.experiments.generalization import GeneralizationRanges, draw_task
from drake_hand.hand.grasp import approach_overlaps, approach_stages, preset_grasp
from drake_hand.scenario import load_scenario

a, b = (int(v) for v in sys.argv[1].split(":"))
assert b <= 10000, "tuning seeds only"
want = sys.argv[2] if len(sys.argv) > 2 else "box"
base = load_scenario("diagrams/realistic.yaml")
rows = []
for seed in range(a, b):
    sc, task = draw_task(base, GeneralizationRanges(), seed)
    if task["shape"] != want:
        continue
    q = preset_grasp(sc)
    (squeeze,) = approach_overlaps(sc, [approach_stages(q)], samples_per_stage=1)
    today, curled = approach_overlaps(sc, [approach_stages(q), approach_stages(q, over_curl=True)])
    rows.append((seed, today, curled, squeeze))
    print(f"seed {seed:3d}: at the stage ends {squeeze * 1e3:4.1f} mm; deepest today "
          f"{today * 1e3:5.1f} mm, over-curl {curled * 1e3:5.1f} mm; middle joints "
          f"{q[1]:.2f} / {q[4]:.2f} rad", flush=True)
r = np.array(rows)
print(f"{len(r)} {want} starts: deepest today median {np.median(r[:, 1]) * 1e3:.1f} mm, over-curl "
      f"{np.median(r[:, 2]) * 1e3:.1f} mm; over-curl at least 0.5 mm shallower on "
      f"{int((r[:, 2] < r[:, 1] - 5e-4).sum())}")
