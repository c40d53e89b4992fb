"""The generalization benchmark: an object and a task drawn per seed from stated ranges.

Each seed draws (from `np.random.default_rng([seed, GENERALIZATION_STREAM])`) a shape (a box
with probability `box_fraction`, otherwise a cylinder), its size and mass, a start and a goal
across the workspace, each at a drawn clearance from the palm plate (moving right or, with
probability `reverse_fraction`, left), on top of a base scenario (default
`diagrams/realistic.yaml`, so the world also differs from the models).
A box is tracked in (x, y, theta). The world's object-mass range, when the base has one, is
rescaled to the drawn mass (the same relative spread). The ranges are `GeneralizationRanges`
(override with a YAML file of its fields: `drake-hand generalize --ranges FILE`).
"""


import copy  # (no `from __future__ import annotations`: yaml_load_typed reads the field types)
import dataclasses as dc
from pathlib import Path

import numpy as np

from drake_hand.hand.hand_sdf import PALM_EDGE_Y
from drake_hand.scenario import Box, Cylinder, Scenario, ScenarioError, validate

GENERALIZATION_STREAM = 0x47454E  # "GEN"


@dc.dataclass
class GeneralizationRanges:
    """[lo, hi] ranges (m, kg) the benchmark draws from, uniformly."""

    box_fraction: float = 0.3
    cylinder_radius: list[float] = dc.field(default_factory=lambda: [0.035, 0.05])
    # Every box of these sides is clipped at its start by the far finger's curled pad on its way
    # to the grasp (it reaches the far face only as a hook), which presses the box onto the palm
    # plate (docs/analysis/box_stall/); up to a 45 mm side the approach is clean, but such boxes
    # are squeezed out of the pinch (docs/results/reachable_boxes/).
    box_side: list[float] = dc.field(default_factory=lambda: [0.06, 0.075])
    height: list[float] = dc.field(default_factory=lambda: [0.12, 0.16])
    mass: list[float] = dc.field(default_factory=lambda: [0.10, 0.25])
    # start and goal |x| (m, the start on one side of the hand's bisecting plane, the goal on
    # the other) and their clearance from the palm plate (m between the object's side toward
    # the palm, at yaw 0, and the plate's face: y = PALM_EDGE_Y + clearance + the cylinder's
    # radius or half the box's side; a drawn y would put large objects inside the plate). From
    # nearly touching to three times the paper's 5 mm.
    start_abs_x: list[float] = dc.field(default_factory=lambda: [0.03, 0.05])
    goal_abs_x: list[float] = dc.field(default_factory=lambda: [0.03, 0.05])
    start_clearance: list[float] = dc.field(default_factory=lambda: [0.002, 0.015])
    goal_clearance: list[float] = dc.field(default_factory=lambda: [0.002, 0.015])
    reverse_fraction: float = 0.5


def load_ranges(path: Path | None) -> GeneralizationRanges:
    if path is None:
        return GeneralizationRanges()
    from pydrake.common.yaml import yaml_load_typed

    try:
        r = yaml_load_typed(schema=GeneralizationRanges, filename=str(path),
                            defaults=GeneralizationRanges())
    except RuntimeError as e:
        raise ScenarioError(f"{Path(path).name}: {str(e).strip().splitlines()[0]}") from None
    for f in dc.fields(r):
        v = getattr(r, f.name)
        if isinstance(v, list) and (len(v) != 2 or v[0] > v[1]):
            raise ScenarioError(f"{f.name} must be [lo, hi] with lo <= hi, got {v!r}")
    return r


def draw_task(base: Scenario, ranges: GeneralizationRanges, seed: int) -> tuple[Scenario, dict]:
    """(the seed's scenario, a description of its task) on top of `base`."""
    rng = np.random.default_rng([int(seed), GENERALIZATION_STREAM])
    u = lambda lohi: float(lohi[0] + rng.uniform() * (lohi[1] - lohi[0]))  # noqa: E731
    is_box = rng.uniform() < ranges.box_fraction
    radius, side, height, mass = (u(ranges.cylinder_radius), u(ranges.box_side),
                                  u(ranges.height), u(ranges.mass))
    half_y = side / 2 if is_box else radius  # the object's extent toward the palm at yaw 0
    start = [-u(ranges.start_abs_x), PALM_EDGE_Y + u(ranges.start_clearance) + half_y]
    goal = [u(ranges.goal_abs_x), PALM_EDGE_Y + u(ranges.goal_clearance) + half_y]
    if rng.uniform() < ranges.reverse_fraction:
        start[0], goal[0] = -start[0], -goal[0]
    s = copy.deepcopy(base)
    o = s.object
    o.shape = Box(size=[side, side, height]) if is_box else Cylinder(radius=radius,
                                                                     height=height)
    m0, o.mass = o.mass, mass
    o.initial_xy, o.goal_xy, o.initial_theta = start, goal, 0.0
    if is_box:
        s.estimator.state = "xytheta"
    w = s.world.object_mass
    if isinstance(w, list):
        s.world.object_mass = [w[0] / m0 * mass, w[1] / m0 * mass]
    elif w is not None:
        s.world.object_mass = float(w) / m0 * mass
    validate(s)
    task = {"shape": "box" if is_box else "cylinder",
            "size_m": [side, side, height] if is_box else [radius, height],
            "mass_kg": mass, "start_xy": start, "goal_xy": goal,
            "distance_m": float(np.hypot(goal[0] - start[0], goal[1] - start[1]))}
    return s, task


SHAPES = ("box", "cylinder")


def make_generalization_jobs(base: Scenario, ranges: GeneralizationRanges, modes, seed_set,
                             out_dir: Path, replays: bool = True,
                             max_time: float | None = None, shapes=SHAPES) -> list:
    """One TrialJob per (mode, seed) whose drawn object's shape is in `shapes`, each with the
    seed's own scenario and its task."""
    from drake_hand.experiments.machine import scenario_hash, scenario_yaml
    from drake_hand.experiments.runner import TrialJob

    out_dir = Path(out_dir)
    jobs = []
    for mode in modes:
        first = True
        for seed in seed_set.seeds:
            s, task = draw_task(base, ranges, seed)
            if task["shape"] not in shapes:
                continue
            s.estimator.sensing = mode
            digest = scenario_hash(s)
            jobs.append(TrialJob(
                scenario_yaml=scenario_yaml(s), scenario_hash=digest, sensing=mode,
                seed=int(seed), seed_set=seed_set.name,
                result_path=str(out_dir / "trials" / f"{mode}_{seed}_{digest[:12]}.json"),
                replay_path=(str(out_dir / "replays" / f"{mode}_{seed}.html")
                             if replays and first else None),
                max_time=max_time, task=task))
            first = False
    return jobs
