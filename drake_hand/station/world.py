"""The simulated world of one trial: the scenario's `world:` section drawn from the trial seed.

`sample_world(scenario.world, seed)` turns every range into a value (uniform in [lo, hi], from
`np.random.default_rng([seed, WORLD_STREAM])`, so the draw is the seed's alone);
`station_scenario(scenario, values)` is the copy of the scenario the simulated station is built
from. The estimator and the controller keep the nominal scenario.
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np

from drake_hand.scenario import Box, Capsule, Cylinder, Scenario, Sphere, WorldConfig

WORLD_STREAM = 0x574F524C  # "WORL"; the same constant as experiments/seeds.py records
NUM_SENSORS = 8
PER_SENSOR = {"tof_offset_mm": 1}  # fields drawn per sensor -> their sub-stream


def sample_world(world: WorldConfig, seed: int | None) -> dict:
    """{field: value} for every field that is set; ranges are drawn from `seed` (0 if None).
    Fields are drawn in declaration order, one uniform number per field whether it is a range
    or not, so adding a range to one field leaves the others' draws unchanged."""
    seed = 0 if seed is None else int(seed)
    rng = np.random.default_rng([seed, WORLD_STREAM])
    out = {}
    for f in dc.fields(world):
        u = rng.uniform()
        v = getattr(world, f.name)
        if v is None:
            continue
        if f.name in PER_SENSOR:  # one draw per sensor, from the field's own stream
            lo, hi = (v, v) if not isinstance(v, list) else v
            u8 = np.random.default_rng([seed, WORLD_STREAM, PER_SENSOR[f.name]]).uniform(
                size=NUM_SENSORS)
            out[f.name] = [float(lo + x * (hi - lo)) for x in u8]
        elif isinstance(v, list):
            lo, hi = float(v[0]), float(v[1])
            out[f.name] = lo + u * (hi - lo)
        else:
            out[f.name] = float(v)
    return out


def _scaled(shape, k: float):
    if isinstance(shape, Cylinder):
        return Cylinder(radius=shape.radius * k, height=shape.height * k)
    if isinstance(shape, Box):
        return Box(size=[v * k for v in shape.size])
    if isinstance(shape, Sphere):
        return Sphere(radius=shape.radius * k)
    if isinstance(shape, Capsule):
        return Capsule(radius=shape.radius * k, length=shape.length * k)
    raise TypeError(f"unknown object shape {shape!r}")


def station_scenario(scenario: Scenario, values: dict) -> Scenario:
    """A copy of `scenario` with the world's `values` (from `sample_world`) applied: what the
    simulated station (plant, ToF, servo limit) is built from."""
    s = copy.deepcopy(scenario)
    if not values:
        return s
    o, tof = s.object, s.tof
    if "table_friction" in values:
        o.mu_table = values["table_friction"]
    if "pad_friction" in values:
        o.mu_fingertip = values["pad_friction"]
    if "object_mass" in values:
        o.mass = values["object_mass"]
    if "object_scale" in values:
        o.shape = _scaled(o.shape, values["object_scale"])
    if "tof_noise_std_mm" in values:
        tof.noise_std_mm = values["tof_noise_std_mm"]
    if "tof_glitch_probability" in values:
        tof.glitch_probability = values["tof_glitch_probability"]
    if "tof_cone_half_angle_deg" in values:
        tof.cone_half_angle_deg = values["tof_cone_half_angle_deg"]
    if "tof_offset_mm" in values:
        tof.offset_mm = list(values["tof_offset_mm"])
    if "servo_current_limit" in values:
        s.servo.current_limit = values["servo_current_limit"]
    s.world = WorldConfig()  # applied: the station's copy has no world left to draw
    return s
