"""The particle filter's error at a grasp that does not move: the floor under the error that
trials make while the object is still (docs/realistic_world.md).

At the preset grasp with the object at x = -30, 0, +30 mm, the joints held (so the motion model
predicts no displacement and only the random walk moves the particles), ToF readings from the
station's ray caster with the given noise; the mean error of updates 50-150 of 150, two noise
seeds per grasp, for the filter's random walk at 0.8 mm (the default) and smaller. Then, at
3.5 mm of noise and the default walk, the realistic world's sensing mismatches one at a time:
a 6-degree cone (19 rays, nearest hit), the object 1.5 % larger or smaller than the filter's,
per-sensor range offsets drawn from U(-3, 3) mm (four draws). Last, how fast the filter pulls
back an estimate that starts 3 mm off (particles drawn 1.5 mm about the offset pose).

    python docs/analysis/still_grasp_floor.py
"""

import copy
import dataclasses as dc

import numpy as np

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.bench import GraspData
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import Cylinder, Scenario

GRASP_XS = (-0.03, 0.0, 0.03)  # m
TOF_NOISE_MM = (1.5, 3.5)  # the nominal world's, and the middle of the realistic range
WALKS_M = (0.0008, 0.0004, 0.0002, 0.0001)


def error_series_mm(walk: float, tof_noise_mm: float, x: float, seed: int,
                    steps: int = 150, cone_deg: float = 0.0, scale: float = 1.0,
                    offsets_mm=(), start_offset=None) -> np.ndarray:
    """The estimate's planar error (mm) after each of steps + 1 updates at the held grasp."""
    scenario = Scenario()
    scenario.object.initial_xy = [x, 0.045]
    world = copy.deepcopy(scenario)
    world.tof.noise_std_mm = tof_noise_mm
    world.tof.cone_half_angle_deg, world.tof.cone_rays = cone_deg, 19
    world.tof.offset_mm = [float(v) for v in offsets_mm]
    shape = scenario.object.shape
    world.object.shape = Cylinder(radius=shape.radius * scale, height=shape.height)
    data = GraspData(world)
    model = copy.deepcopy(scenario)
    model.estimator.motion_noise_std = [walk, walk, 0.01]
    est = ParticleFilterEstimator(model)
    q = preset_grasp(scenario, xy=(x, 0.045))
    pose = np.array([x, 0.045, 0.0])
    rng = np.random.default_rng(seed)
    s = est.initial_state()
    if start_offset is not None:
        start = pose[:2] + np.asarray(start_offset, float)
        s = dc.replace(s, particles=start + np.random.default_rng(seed).normal(
            size=s.particles.shape) * 0.0015)
    errors = []
    for _ in range(steps + 1):
        s = est.step(s, q, data.readings(q, pose, rng))
        errors.append(np.linalg.norm(s.mean[:2] - pose[:2]) * 1e3)
    return np.array(errors)


def still_error_mm(*args, **kwargs) -> float:
    """The mean error of updates 50-150 (`error_series_mm`'s arguments)."""
    return float(np.mean(error_series_mm(*args, **kwargs)[50:]))


def main() -> None:
    for noise in TOF_NOISE_MM:
        for walk in WALKS_M:
            e = [still_error_mm(walk, noise, x, seed) for x in GRASP_XS for seed in (0, 1)]
            print(f"ToF noise {noise} mm, random walk {walk * 1e3:.1f} mm per update: "
                  f"error {np.mean(e):.2f} mm (per grasp and seed {np.round(e, 2)})")
    walk, noise = WALKS_M[0], 3.5
    for name, kw in (("the cone, 6 degrees", {"cone_deg": 6.0}),
                     ("the object 1.5 % larger", {"scale": 1.015}),
                     ("the object 1.5 % smaller", {"scale": 0.985})):
        e = [still_error_mm(walk, noise, x, seed, **kw) for x in GRASP_XS for seed in (0, 1)]
        print(f"ToF noise {noise} mm and {name}: error {np.mean(e):.2f} mm")
    draws = np.random.default_rng(7).uniform(-3.0, 3.0, (4, 8))
    e = [still_error_mm(walk, noise, x, i, offsets_mm=d) for i, d in enumerate(draws)
         for x in GRASP_XS]
    print(f"ToF noise {noise} mm and range offsets U(-3, 3) mm: error {np.mean(e):.2f} mm "
          f"(four draws x three grasps, max {np.max(e):.2f})")
    for off in ((0.003, 0.0), (0.0, 0.003), (-0.003, 0.0)):
        e = np.mean([error_series_mm(walk, noise, x, seed, steps=60, start_offset=off)
                     for x in GRASP_XS for seed in (0, 1)], axis=0)
        print(f"ToF noise {noise} mm, starting {np.multiply(off, 1e3)} mm off: error after "
              f"0.1 / 0.33 / 1 / 2 s {e[2]:.2f} / {e[9]:.2f} / {e[29]:.2f} / {e[59]:.2f} mm")


if __name__ == "__main__":
    main()
