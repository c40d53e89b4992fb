"""The particle filter's error at a grasp that does not move: the floor under the error that
trials make while the object is still (docs/realistic_world.md).

At the preset grasp with the object at x = -30, 0, +30 mm, the joints held (so the motion model
predicts no displacement and only the random walk moves the particles), ToF readings from the
station's ray caster with the given noise; the mean error of updates 50-150 of 150, two noise
seeds per grasp, for the filter's random walk at 0.8 mm (the default) and smaller.

    python docs/analysis/still_grasp_floor.py
"""

import copy

import numpy as np

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.bench import GraspData
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import Scenario

GRASP_XS = (-0.03, 0.0, 0.03)  # m
TOF_NOISE_MM = (1.5, 3.5)  # the nominal world's, and the middle of the realistic range
WALKS_M = (0.0008, 0.0004, 0.0002, 0.0001)


def still_error_mm(walk: float, tof_noise_mm: float, x: float, seed: int,
                   steps: int = 150) -> float:
    scenario = Scenario()
    scenario.object.initial_xy = [x, 0.045]
    world = copy.deepcopy(scenario)
    world.tof.noise_std_mm = tof_noise_mm
    data = GraspData(world)
    model = copy.deepcopy(scenario)
    model.estimator.motion_noise_std = [walk, walk, 0.01]
    est = ParticleFilterEstimator(model)
    q = preset_grasp(scenario, xy=(x, 0.045))
    pose = np.array([x, 0.045, 0.0])
    rng = np.random.default_rng(seed)
    s = est.initial_state()
    errors = []
    for k in range(steps + 1):
        s = est.step(s, q, data.readings(q, pose, rng))
        if k >= 50:
            errors.append(np.linalg.norm(s.mean[:2] - pose[:2]) * 1e3)
    return float(np.mean(errors))


def main() -> None:
    for noise in TOF_NOISE_MM:
        for walk in WALKS_M:
            e = [still_error_mm(walk, noise, x, seed) for x in GRASP_XS for seed in (0, 1)]
            print(f"ToF noise {noise} mm, random walk {walk * 1e3:.1f} mm per update: "
                  f"error {np.mean(e):.2f} mm (per grasp and seed {np.round(e, 2)})")


if __name__ == "__main__":
    main()
