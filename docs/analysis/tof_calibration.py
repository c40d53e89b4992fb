"""The ToF calibration against the hand (`drake_hand/estimation/calibration.py`) on the realistic
world's draws, and what it does to the filter's floor at the grasps trials held still
(docs/realistic_world.md, "A calibration against the hand").

For each trial of the realistic tuning run with the joints (seeds 0-9): the calibration that
`estimator.calibration: sweep` runs in that trial (`experiments/trial.py`,
`simulated_calibration`: 169 configurations, 3 readings each, read by the station's ray caster
with the trial's drawn sensing and no object in the hand), the fit, its error against
the drawn offsets and cone; then, at that trial's still grasps (`task_grasp_floor.py`), the
filter's error with the trial's realistic sensing for the nominal filter, the fitted
calibration and the exact one (the drawn values).

    python docs/analysis/tof_calibration.py [--mounting diagrams/realistic_mounting.yaml]
                                            [--encoders diagrams/realistic_encoders.yaml]

Output: docs/results/oracle_calibration/tof_calibration.txt. With `--mounting F` each trial's
sensors also get the beam tilts that F's `world.tof_mount_error_deg` draws for its seed (the
other fields are the trial's own draws): docs/results/unmodeled_mounting/tof_calibration.txt.
The "exact calibration" then gives the drawn offsets and cone, not the tilts. With
`--encoders F` the joint encoders also read each joint off by the zero errors that F's
`world.encoder_offset_deg` draws for the seed (the fit and the filter get the joints as read):
docs/results/encoder_offsets/tof_calibration.txt.
"""

import argparse
import copy
import glob
import json

import numpy as np
from scipy import stats
from task_grasp_floor import DEFAULT_DIRS, filter_error_mm, still_grasps, world_sensing

from drake_hand.experiments.seeds import seed_streams
from drake_hand.experiments.calibration_sweep import simulated_calibration
from drake_hand.scenario import load_scenario
from drake_hand.station.world import sample_world


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mounting", default=None)
    ap.add_argument("--encoders", default=None)
    args = ap.parse_args()
    mounting = load_scenario(args.mounting).world if args.mounting else None
    encoders = load_scenario(args.encoders).world if args.encoders else None
    nominal = load_scenario()
    nominal.world = type(nominal.world)()
    rows, fits = [], []
    for path in sorted(glob.glob(f"{DEFAULT_DIRS[0]}/trials/proximity_*.json")):
        trial = json.load(open(path))
        world = trial["world"]
        sensing = world_sensing(nominal, world)
        if mounting is not None:
            sensing.tof.mount_error_deg = sample_world(mounting, trial["seed"])[
                "tof_mount_error_deg"]
        if encoders is not None:
            sensing.encoders.offset_deg = sample_world(encoders, trial["seed"])[
                "encoder_offset_deg"]
        # as `estimator.calibration: sweep` calibrates in the trial (the trial's ToF seed)
        cal = simulated_calibration(nominal, sensing, seed_streams(trial["seed"])["tof"])
        err = np.asarray(cal.offset_mm) - np.asarray(world["tof_offset_mm"])
        fits.append((world["tof_cone_half_angle_deg"], cal.cone_half_angle_deg, err))
        print(f"seed {trial['seed']}: cone drawn {world['tof_cone_half_angle_deg']:.1f}, fitted "
              f"{cal.cone_half_angle_deg:.1f} deg; offset error per sensor {np.round(err, 2)} mm "
              f"(readings used {cal.used})", flush=True)
        model = copy.deepcopy(nominal)
        fitted = cal.apply(model)
        exact = copy.deepcopy(model)
        exact.estimator.tof_offset_mm = list(world["tof_offset_mm"])
        exact.estimator.cone_half_angle_deg = world["tof_cone_half_angle_deg"]
        for k, (t, q6, xy, _) in enumerate(still_grasps(trial)):
            seed = trial["seed"] * 100 + k
            rows.append({name: filter_error_mm(m, sensing, q6, xy, xy, seed)
                         for name, m in (("nominal filter", model), ("fitted calibration", fitted),
                                         ("exact calibration", exact))})
    cone_err = np.array([f[1] - f[0] for f in fits])
    off_err = np.concatenate([f[2] for f in fits])
    print(f"\ncalibration over {len(fits)} draws: cone error {np.mean(cone_err):+.2f} deg mean, "
          f"{np.sqrt(np.mean(cone_err ** 2)):.2f} RMS; offset error {np.mean(off_err):+.2f} mm mean, "
          f"{np.sqrt(np.mean(off_err ** 2)):.2f} RMS, {np.max(np.abs(off_err)):.2f} at most")
    base = np.array([r["nominal filter"] for r in rows])
    print(f"the filter's error at {len(rows)} still grasps, realistic sensing (mm):")
    for name in rows[0]:
        v = np.array([r[name] for r in rows])
        line = f"  {name}: {v.mean():.2f} (median {np.median(v):.2f})"
        if name != "nominal filter":
            line += (f"; paired against the nominal filter {np.mean(v - base):+.2f}, "
                     f"Wilcoxon p = {stats.wilcoxon(v, base).pvalue:.2g}")
        print(line)


if __name__ == "__main__":
    main()
