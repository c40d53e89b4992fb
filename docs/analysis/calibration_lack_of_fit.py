"""The sweep calibration's lack-of-fit test (`estimation/calibration.py`, `lack_of_fit`) on the
realistic world's tuning draws, with the joints read exactly and with encoder zero errors
(docs/realistic_world.md, "Encoder zero errors"): for each of seeds 0-9 of each scenario, the
calibration that `estimator.calibration: sweep` fits before that trial, its largest lack-of-fit
F over the eight sensors, the sensors it names (F above `LACK_OF_FIT_F`) and the fitted offsets'
largest error against the drawn ones.

    python docs/analysis/calibration_lack_of_fit.py [SCENARIO ...]

(default: diagrams/realistic.yaml and diagrams/realistic_encoders.yaml). Output:
docs/results/encoder_offsets/lack_of_fit.txt.
"""

import sys

import numpy as np

from drake_hand.experiments.calibration_sweep import simulated_calibration
from drake_hand.experiments.seeds import seed_streams
from drake_hand.scenario import load_scenario
from drake_hand.station.world import sample_world, station_scenario

DEFAULT = ("diagrams/realistic.yaml", "diagrams/realistic_encoders.yaml")


def main(names) -> None:
    nominal = load_scenario()  # the realistic scenarios' task and models are the default's
    nominal.world = type(nominal.world)()
    for name in names:
        world = load_scenario(name).world
        for seed in range(10):
            drawn = sample_world(world, seed)
            cal = simulated_calibration(nominal, station_scenario(nominal, drawn),
                                        seed_streams(seed)["tof"])
            error = np.asarray(cal.offset_mm) - drawn["tof_offset_mm"]
            print(f"{name.split('/')[-1]} {seed} max F {max(cal.lack_of_fit_f):.1f} named "
                  f"{cal.misfit_sensors()} offset err max {np.abs(error).max():.2f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
