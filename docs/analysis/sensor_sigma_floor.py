"""The filter's error at the grasps realistic trials held still (as `task_grasp_floor.py`) for
several beam-model sigmas (`estimator.sigma_mm`; the paper's 5 mm), under each trial's own
realistic sensing and under the nominal sensing: does a wider or narrower likelihood lower the
realistic world's floor without raising the nominal one? The particles start 3 mm off the true
pose (toward +x, the task's direction, and toward the palm, in turn): started at the truth, a
filter that learns less from the readings looks better.

    python docs/analysis/sensor_sigma_floor.py [TRIAL_DIR ...]

(default: the realistic tuning run of seeds 0-19 on the family-26 VM,
docs/results/noise_floor/real_base). Prints per-sigma means and paired Wilcoxon tests against
5 mm.
"""

import copy
import glob
import json
import sys

import numpy as np
from scipy import stats

sys.path.insert(0, "docs/analysis")
from task_grasp_floor import filter_error_mm, still_grasps, world_sensing  # noqa: E402

from drake_hand.scenario import load_scenario  # noqa: E402

DEFAULT_DIRS = ("docs/results/noise_floor/real_base",)
SIGMAS_MM = (3.0, 5.0, 8.0, 12.0)
START_OFFSETS_M = (np.array([0.003, 0.0]), np.array([0.0, -0.003]))


def main(dirs) -> None:
    nominal = load_scenario()
    nominal.world = type(nominal.world)()
    rows = []
    for d in dirs:
        for path in sorted(glob.glob(f"{d}/trials/proximity_*.json")):
            trial = json.load(open(path))
            world = trial["world"]
            sensings = (("realistic", world_sensing(nominal, world)),
                        ("nominal", world_sensing(nominal, world, only_nominal=True)))
            for k, (t, q6, xy, _) in enumerate(still_grasps(trial)):
                seed = trial["seed"] * 100 + k
                row = {}
                for sigma in SIGMAS_MM:
                    model = copy.deepcopy(nominal)
                    model.object.initial_xy = list(trial["series"]["true_xy"][0])
                    model.estimator.sigma_mm = sigma
                    for w, sensing in sensings:
                        row[(w, sigma)] = float(np.mean([filter_error_mm(
                            model, sensing, q6, xy, np.asarray(xy) + off, seed)
                            for off in START_OFFSETS_M]))
                rows.append(row)
                print(f"seed {trial['seed']} t={t:5.1f}: " + ", ".join(
                    f"{w} {s:g} {v:.2f}" for (w, s), v in row.items()), flush=True)
    print(f"\n{len(rows)} still grasps ({', '.join(dirs)}); mean error over updates 30-90 (mm):")
    for world in ("realistic", "nominal"):
        base = np.array([r[(world, 5.0)] for r in rows])
        for sigma in SIGMAS_MM:
            v = np.array([r[(world, sigma)] for r in rows])
            line = f"  {world}, sigma {sigma:g} mm: {v.mean():.2f} (median {np.median(v):.2f})"
            if sigma != 5.0:
                line += (f"; paired against 5 mm {np.mean(v - base):+.2f}, Wilcoxon p = "
                         f"{stats.wilcoxon(v, base).pvalue:.2g}")
            print(line)


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT_DIRS)
