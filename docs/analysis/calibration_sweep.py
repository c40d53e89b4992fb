"""The ToF calibration sweep of `drake-hand calibrate` against the drawn sensors of the realistic
world, next to the quick sweep that `estimator.calibration: sweep` runs before a trial
(docs/realistic_world.md, "The sweep on the hand: drake-hand calibrate").

For each of the realistic tuning seeds 0-9's draws: the sweep through the simulated station
(`calibrate_simulated`: the brake sequences, the holds, the measured joints and ranges, 7 x 7
configurations) and the kinematic one (`simulated_calibration`: 13 x 13 configurations set
directly, 3 readings each), each fitted with the nominal filter's model and compared with the
drawn offsets and cone. With `--emulated N`, also the first N seeds through the emulated
hardware path (servos and board on pseudo-terminals, the real driver, LCM memq://; about 90 s
of wall clock each).

    python docs/analysis/calibration_sweep.py [--emulated 3]

Output: docs/results/oracle_calibration/calibration_sweep.txt. With `--scenario F
--kinematic-only` the kinematic sweep alone in another world, e.g. with the beams' mounting
errors (`--scenario diagrams/realistic_mounting.yaml`:
docs/results/unmodeled_mounting/calibration_kinematic.txt); the truth there has no direction
term, so what the fit absorbs of the tilts shows as offset and cone error.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from drake_hand.experiments import calibration_sweep as cs
from drake_hand.experiments.seeds import seed_streams
from drake_hand.scenario import load_scenario, scenario_file
from drake_hand.station.world import sample_world, station_scenario

SEEDS = range(10)


def errors(cal, truth) -> tuple:
    e = np.asarray(cal.offset_mm) - np.asarray(truth["tof_offset_mm"])
    return e, cal.cone_half_angle_deg - truth["cone_half_angle_deg"]


def summary(name, rows) -> str:
    off = np.concatenate([r[0] for r in rows])
    cone = np.array([r[1] for r in rows])
    return (f"{name} ({len(rows)} draws): offsets {np.sqrt(np.mean(off ** 2)):.2f} mm RMS, "
            f"{np.max(np.abs(off)):.2f} at most, mean {np.mean(off):+.2f}; cone "
            f"{np.sqrt(np.mean(cone ** 2)):.2f} deg RMS, {np.max(np.abs(cone)):.2f} at most")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--emulated", type=int, default=0)
    ap.add_argument("--scenario", default=str(scenario_file("realistic.yaml")))
    ap.add_argument("--kinematic-only", action="store_true")
    args = ap.parse_args()
    realistic = load_scenario(args.scenario)
    arms = {"through the station (drake-hand calibrate)": [], "kinematic (calibration: sweep)": [],
            "through the emulated hardware": []}
    for seed in SEEDS:
        sensing = station_scenario(realistic, sample_world(realistic.world, seed))
        kin = cs.simulated_calibration(realistic, sensing, seed_streams(seed)["tof"])
        rows = [("kinematic (calibration: sweep)", kin)]
        if args.kinematic_only:
            truth = cs.sensor_truth(sensing)
            tilts = np.hypot(*np.reshape(sensing.tof.mount_error_deg or [0.0] * 16, (8, 2)).T)
            about = f", tilts {np.round(tilts, 2)} deg"
        else:
            run = cs.calibrate_simulated(realistic, seed=seed, steps=7)
            truth = run.truth
            rows.insert(0, ("through the station (drake-hand calibrate)", run.calibration))
            about = (f"; {len(run.record.readings_mm)} samples in {run.plan.duration:.0f} s of "
                     "sweep")
        if seed < args.emulated:
            with tempfile.TemporaryDirectory() as d:
                em = cs.calibrate_emulated(realistic, Path(d), seed=seed, steps=7,
                                           echo=lambda *_: None)
            rows.append(("through the emulated hardware", em.calibration))
        print(f"seed {seed}: drawn cone {truth['cone_half_angle_deg']:.2f} deg, offsets "
              f"{np.round(truth['tof_offset_mm'], 2)} mm{about}", flush=True)
        for name, cal in rows:
            e, c = errors(cal, truth)
            arms[name].append((e, c))
            print(f"  {name}: cone {cal.cone_half_angle_deg:.2f} ({c:+.2f}), offset errors "
                  f"{np.round(e, 2)}", flush=True)
    print()
    for name, rows in arms.items():
        if rows:
            print(summary(name, rows))


if __name__ == "__main__":
    main()
