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

from drake_hand.hand.plant import JOINT_NAMES
from drake_hand.scenario import Box, Capsule, Cylinder, Scenario, Sphere, WorldConfig
from drake_hand.sensing.tof_system import NUM_BEAMS

WORLD_STREAM = 0x574F524C  # "WORL"; the same constant as experiments/seeds.py records
NUM_SENSORS = NUM_BEAMS
NUM_JOINTS = len(JOINT_NAMES)
# Fields drawn per sensor or per joint -> (their own sub-stream, how many values).
PER_ELEMENT = {"tof_offset_mm": (1, NUM_SENSORS), "tof_mount_error_deg": (2, NUM_SENSORS),
               "encoder_offset_deg": (4, NUM_JOINTS)}
MOUNT_AXIS_STREAM = 3  # the sub-stream of the mounting errors' axes (azimuth across the beam)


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
        if f.name in PER_ELEMENT:  # one draw per sensor or joint, from the field's own stream
            lo, hi = (v, v) if not isinstance(v, list) else v
            stream, count = PER_ELEMENT[f.name]
            draws = np.random.default_rng([seed, WORLD_STREAM, stream]).uniform(size=count)
            out[f.name] = [float(lo + x * (hi - lo)) for x in draws]
            if f.name == "tof_mount_error_deg":
                out[f.name] = _mount_rotations(out[f.name], seed)
        elif isinstance(v, list):
            lo, hi = float(v[0]), float(v[1])
            out[f.name] = lo + u * (hi - lo)
        else:
            out[f.name] = float(v)
    return out


def _mount_rotations(tilts_deg, seed: int) -> list[float]:
    """tof.mount_error_deg (16 values, deg: about each sensor frame's x, then y) for beams
    tilted by `tilts_deg` (8) about axes across the beam at azimuths drawn uniformly from the
    seed's `MOUNT_AXIS_STREAM`."""
    phi = np.random.default_rng([seed, WORLD_STREAM, MOUNT_AXIS_STREAM]).uniform(
        0.0, 2.0 * np.pi, size=NUM_SENSORS)
    return [float(v) for t, p in zip(tilts_deg, phi) for v in (t * np.cos(p), t * np.sin(p))]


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


# Where each world field lands in the station's scenario: (section, attribute); the object's
# scale is applied to its shape instead (`_scaled`).
WORLD_TARGETS = {
    "table_friction": ("object", "mu_table"),
    "pad_friction": ("object", "mu_fingertip"),
    "object_mass": ("object", "mass"),
    "tof_noise_std_mm": ("tof", "noise_std_mm"),
    "tof_glitch_probability": ("tof", "glitch_probability"),
    "tof_cone_half_angle_deg": ("tof", "cone_half_angle_deg"),
    "tof_offset_mm": ("tof", "offset_mm"),
    "tof_mount_error_deg": ("tof", "mount_error_deg"),
    "servo_current_limit": ("servo", "current_limit"),
    "encoder_offset_deg": ("encoders", "offset_deg"),
}
assert set(WORLD_TARGETS) | {"object_scale"} == {f.name for f in dc.fields(WorldConfig)}


def station_scenario(scenario: Scenario, values: dict) -> Scenario:
    """A copy of `scenario` with the world's `values` (from `sample_world`) applied: what the
    simulated station (plant, ToF, servo limit) is built from."""
    s = copy.deepcopy(scenario)
    if not values:
        return s
    for name, value in values.items():
        if name == "object_scale":
            s.object.shape = _scaled(s.object.shape, value)
        else:
            section, attribute = WORLD_TARGETS[name]
            setattr(getattr(s, section), attribute,
                    list(value) if isinstance(value, list) else value)
    s.world = WorldConfig()  # applied: the station's copy has no world left to draw
    return s
