"""Whether the calibration's lack-of-fit test (`calibration.lack_of_fit`) names the trials that
go wrong: for each proximity trial of a run with `estimator.calibration: sweep`, the
calibration its trial fitted (the same draw and noise seed), whether it named a sensor, the
fitted offsets' largest error, and the trial's outcome; then success and pose error with and
without a named sensor, Fisher's exact test on the successes (docs/realistic_world.md,
"Encoder zero errors").

    python docs/analysis/lack_of_fit_outcomes.py [RUN_DIR]

(default: docs/results/encoder_offsets/real_eval_sweep). Output:
docs/results/encoder_offsets/lack_of_fit_outcomes.txt.
"""

import glob
import json
import sys

import numpy as np
from scipy import stats

from drake_hand.experiments.calibration_sweep import simulated_calibration
from drake_hand.experiments.seeds import seed_streams
from drake_hand.scenario import load_scenario
from drake_hand.station.world import station_scenario

DEFAULT = "docs/results/encoder_offsets/real_eval_sweep"


def main(run: str) -> None:
    nominal = load_scenario()  # the realistic scenarios' task and models are the default's
    nominal.world = type(nominal.world)()
    rows = []
    for path in sorted(glob.glob(f"{run}/trials/proximity_*.json")):
        trial = json.load(open(path))
        world = trial["world"]
        cal = simulated_calibration(nominal, station_scenario(nominal, world),
                                    seed_streams(trial["seed"])["tof"])
        error = float(np.abs(np.asarray(cal.offset_mm) - world["tof_offset_mm"]).max())
        named = bool(cal.misfit_sensors())
        rows.append((named, trial["success"], trial["avg_pose_error_mm"], error))
        print(f"seed {trial['seed']}: named {[j + 1 for j in cal.misfit_sensors()]} (max F "
              f"{max(cal.lack_of_fit_f):.1f}), offsets {error:.2f} mm off at most; "
              f"{'success' if trial['success'] else 'failure'}, pose error "
              f"{trial['avg_pose_error_mm']:.2f} mm", flush=True)
    r = np.array(rows, float)
    for flag, label in ((1.0, "named a sensor"), (0.0, "named none")):
        sel = r[:, 0] == flag
        print(f"{label}: {int(sel.sum())} trials, {int(r[sel, 1].sum())} successes, pose error "
              f"{r[sel, 2].mean():.2f} mm mean, offsets {r[sel, 3].mean():.2f} mm off at most "
              f"(mean over trials)")
    table = [[int(((r[:, 0] == f) & (r[:, 1] == 1)).sum()), int(((r[:, 0] == f) & (r[:, 1] == 0)).sum())]
             for f in (1.0, 0.0)]
    print(f"successes named / not named: Fisher's exact p = {stats.fisher_exact(table).pvalue:.3g}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else DEFAULT)
