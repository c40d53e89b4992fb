"""Which of the eight ToF beams see the object along a task, and what the fingertip's module
layout (`fingertip.tof_arc_tilt_deg`, `fingertip.tof_spacing_deg`) does to that.

At settled grasps along a task (the object from its initial to its goal position; the preset
grasp pressed 3 mm into the object and settled in the station for 0.6 s,
`wiring.mid_task_state`), every beam is cast with the project's one ray caster against the
perception geometry the simulated sensor uses (`sensing.beams.BeamGeometry` of a plant built
from the layout's SDF), and its end is classed as: the object, the palm, the other finger, the
table, or nothing (no hit, or a hit beyond `tof.no_target_beyond_mm`, which the VL6180X
reports as no target). The beam axis only (an ideal beam, the particle filter's model).

Two grasp modes:
- "fixed": the default layout's grasps, with each layout's beams: what the sensing alone
  changes (the module frames have no collision geometry, so the pads and the contacts are the
  same by construction; `collision_geometry_unchanged` checks the SDF text).
- "follows": each layout's own preset grasp (its "object ahead of the module arc" depends on
  the arc's direction), settled in its own station: what changing the hand does, grasp
  included; it records per grasp whether both pads touch the object and how far the object
  slid while settling.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import re

import numpy as np

from drake_hand.geometry.raycast import cast
from drake_hand.hand.hand_sdf import hand_sdf
from drake_hand.hand.plant import JOINT_NAMES, make_hand_plant, object_pose
from drake_hand.scenario import Box, FingertipConfig, Scenario, validate
from drake_hand.sensing.beams import BeamGeometry

CATEGORIES = ("object", "palm", "other_finger", "own_finger", "table", "nothing")


def beam_ends(beams: BeamGeometry, plant, plant_context, category_of_target,
              no_target_beyond_m: float):
    """(categories (8,) str, distances (8,) m) of the beams' nearest hits in a plant context.

    `category_of_target(beam, k)` is the class of `beams.targets[k]` seen from beam `beam`."""
    o, d = beams.rays_from_plant(plant, plant_context)
    R, p = beams.target_poses_from_plant(plant, plant_context)
    t = np.stack([cast(o, d, [tgt], [R[k]], [p[k]], exclude_group=beams.sensor_groups)
                  for k, tgt in enumerate(beams.targets)], axis=-1)  # (8, K)
    nearest = np.argmin(t, axis=-1)
    dist = t[np.arange(len(o)), nearest]
    cats = np.array([category_of_target(i, k) if np.isfinite(dist[i]) and
                     dist[i] <= no_target_beyond_m else "nothing"
                     for i, k in enumerate(nearest)])
    return cats, dist


class LayoutCaster:
    """A plant of one scenario (its layout and object) to cast the beams at given states."""

    def __init__(self, scenario: Scenario):
        self.plant, scene_graph, handles, self.diagram = make_hand_plant(scenario)
        self.context = self.plant.CreateDefaultContext()
        self.handles = handles
        self.beams = BeamGeometry.from_plant(self.plant, scene_graph, handles)
        self.scenario = scenario
        self._names = [self.plant.get_body(b).name() for b in self.beams.target_bodies]
        self._beam_side = [self.plant.get_body(b).name().split("_")[0]
                           for b in self.beams.sensor_bodies]

    def category(self, beam: int, k: int) -> str:
        """The class of target k for beam `beam` (a beam ignores its own fingertip only)."""
        if self.beams.is_object_target[k]:
            return "object"
        name = self._names[k]
        if name == "hand_base":
            return "palm"
        if name == "table":
            return "table"
        return "own_finger" if name.startswith(self._beam_side[beam] + "_") else "other_finger"

    def ends(self, q6, obj_xytheta):
        for n, v in zip(JOINT_NAMES, q6):
            self.plant.GetJointByName(n).set_angle(self.context, float(v))
        x, y, th = obj_xytheta
        self.plant.SetFreeBodyPose(self.context, self.handles.object_body,
                                   object_pose(self.scenario, (x, y), th))
        return beam_ends(self.beams, self.plant, self.context, self.category,
                         self.scenario.tof.no_target_beyond_mm / 1000.0)


def with_layout(scenario: Scenario, tilt_deg: float, spacing_deg: float) -> Scenario:
    s = copy.deepcopy(scenario)
    s.fingertip = FingertipConfig(tof_arc_tilt_deg=float(tilt_deg),
                                  tof_spacing_deg=float(spacing_deg))
    validate(s)
    return s


def collision_geometry_unchanged(tilt_deg: float, spacing_deg: float) -> bool:
    """The layout's SDF equals the default's but for the module frames and the header comment."""
    def strip(text):
        text = re.sub(r"<!--.*?-->", "", text, count=1, flags=re.S)
        return [ln for ln in text.splitlines() if "_tof" not in ln]
    return strip(hand_sdf(FingertipConfig(tilt_deg, spacing_deg))) == strip(hand_sdf())


def task_positions(scenario: Scenario, n: int) -> np.ndarray:
    """(n, 2) object positions from the initial to the goal position (a straight line)."""
    a, b = np.asarray(scenario.object.initial_xy), np.asarray(scenario.object.goal_xy)
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def settled_grasp(scenario: Scenario, xy):
    """(q6, object x y theta, pads touching the object (0-2), object slide while settling (m))."""
    from drake_hand.experiments.wiring import count_tip_contacts, held_station
    from drake_hand.hand.grasp import motor_angles_for, preset_grasp

    q = preset_grasp(scenario, xy=xy, squeeze=0.003)
    m = motor_angles_for(scenario, q)
    sim, st = held_station(scenario, (q, m, (xy[0], xy[1], 0.0)), m, np.ones(6), 0.6)
    ctx, pc = sim.station_context(), sim.plant_context()
    q_out = np.array([sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])
    obj = np.array(st.GetOutputPort("sim.object_pose").Eval(ctx))
    contacts = count_tip_contacts(sim.plant, st.GetOutputPort("sim.contact_results").Eval(ctx))
    return q_out, obj, contacts, float(np.hypot(obj[0] - xy[0], obj[1] - xy[1]))


def closed_loop_grasps(scenario: Scenario, seed: int, period: float = 0.5,
                       max_time: float = 40.0):
    """[(q6, object x y theta, pads touching, 0.0)] every `period` s of the manipulation phase
    of one closed loop on the scenario's task (MPPI fed the true pose: the grasps the
    controller makes, not the preset's), until success or `max_time` s of simulation."""
    from drake_hand.experiments.seeds import seed_streams
    from drake_hand.experiments.wiring import ClosedLoop

    s = copy.deepcopy(scenario)
    s.controller.seed = seed_streams(int(seed))["controller"]
    loop = ClosedLoop(s)
    out = []
    while loop.sim.context.get_time() < max_time:
        loop.advance(period)
        if loop.diagnostics().t_contact < 0:
            continue
        pc = loop.sim.plant_context()
        q = np.array([loop.sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])
        out.append((q, loop.out("sim.object_pose"), loop.tips_in_contact(), 0.0))
        if abs(loop.out("sim.object_pose")[0] - s.object.goal_xy[0]) < s.task.success_distance:
            break
    return out


@dc.dataclass
class Task:
    name: str
    scenario: Scenario
    description: dict


def study_tasks(scenario: Scenario, seeds, ranges=None) -> list[Task]:
    """The scenario's own task, then one generalization task per seed drawn on top of it."""
    from drake_hand.experiments.generalization import GeneralizationRanges, draw_task

    tasks = [Task("default", scenario, {"shape": type(scenario.object.shape).__name__.lower(),
                                        "start_xy": list(scenario.object.initial_xy),
                                        "goal_xy": list(scenario.object.goal_xy)})]
    for seed in seeds:
        s, desc = draw_task(scenario, ranges or GeneralizationRanges(), int(seed))
        tasks.append(Task(f"seed{int(seed)}", s, desc))
    return tasks


def _summary(cats_list) -> dict:
    """Fractions of beam ends per category over a list of (8,) category arrays."""
    allc = np.concatenate(cats_list) if cats_list else np.array([])
    n = max(len(allc), 1)
    out = {c: float(np.sum(allc == c) / n) for c in CATEGORIES}
    per_grasp = [float(np.mean(c == "object")) for c in cats_list]
    out["grasps"] = len(cats_list)
    out["grasps_with_no_beam_on_object"] = int(sum(f == 0 for f in per_grasp))
    halves = [np.mean(np.stack(cats_list)[:, h] == "object") if cats_list else 0.0
              for h in (slice(0, 4), slice(4, 8))]
    out["object_left_tip"], out["object_right_tip"] = float(halves[0]), float(halves[1])
    return out


def beam_study(scenario: Scenario, tilts=(30.0, 45.0, 60.0, 75.0, 90.0),
               spacings=(25.0,), positions: int = 7, seeds=range(10), ranges=None,
               follows: bool = True, closed_loop_seeds=(), closed_loop_generalization=False,
               echo=print) -> dict:
    """The study (module docstring). Returns a JSON-able dict: per layout ("tilt/spacing") and
    grasp mode, the fractions of beam ends per category, over all tasks and per task kind
    (default task, generalization cylinders, generalization boxes), plus per-grasp details.
    `closed_loop_seeds`: also the grasps of closed loops on the default task (mode
    "closed_loop": `closed_loop_grasps`, the default layout's trajectory with each layout's
    beams), one per seed; `closed_loop_generalization`: one closed loop per generalization
    task too (its seed's controller stream)."""
    base = copy.deepcopy(scenario)
    base.fingertip = FingertipConfig()
    tasks = study_tasks(base, seeds, ranges)
    layouts = [(float(t), float(s)) for s in spacings for t in tilts]
    for t, s in layouts:
        with_layout(base, t, s)  # bad layouts fail before any work
    records = []  # one per (mode, layout, task, position)
    for task in tasks:
        xys = task_positions(task.scenario, positions)
        grasps = [settled_grasp(task.scenario, xy) for xy in xys]  # the default layout's
        for t, s in layouts:
            sl = with_layout(task.scenario, t, s)
            caster = LayoutCaster(sl)
            for i, (xy, g) in enumerate(zip(xys, grasps)):
                cats, dist = caster.ends(g[0], g[1])
                records.append(_record("fixed", t, s, task, i, xy, g, cats, dist))
            if follows:
                for i, xy in enumerate(xys):
                    g = g_default = grasps[i]
                    if (t, s) != (base.fingertip.tof_arc_tilt_deg, base.fingertip.tof_spacing_deg):
                        g = settled_grasp(sl, xy)
                    cats, dist = caster.ends(g[0], g[1])
                    rec = _record("follows", t, s, task, i, xy, g, cats, dist)
                    rec["joint_change_deg_max"] = float(np.rad2deg(
                        np.max(np.abs(g[0] - g_default[0]))))
                    records.append(rec)
        if echo:
            f = [r for r in records if r["task"] == task.name and r["mode"] == "fixed"]
            line = ", ".join(f"{r0['tilt_deg']:g}/{r0['spacing_deg']:g}: "
                             f"{np.mean([r['on_object'] for r in f if (r['tilt_deg'], r['spacing_deg']) == (r0['tilt_deg'], r0['spacing_deg'])]):.2f}"
                             for r0 in f[::positions])
            echo(f"{task.name} ({task.description['shape']}): beams on the object {line}")
    loops = [(tasks[0], int(seed)) for seed in closed_loop_seeds]
    if closed_loop_generalization:
        loops += [(task, int(task.name[4:])) for task in tasks[1:]]
    for task, seed in loops:
        grasps = closed_loop_grasps(task.scenario, seed)
        for t, s in layouts:
            caster = LayoutCaster(with_layout(task.scenario, t, s))
            for i, g in enumerate(grasps):
                cats, dist = caster.ends(g[0], g[1])
                rec = _record("closed_loop", t, s, task, i, g[1][:2], g, cats, dist)
                rec["seed"] = int(seed)
                records.append(rec)
        if echo:
            on = {(t, s): np.mean([r["on_object"] for r in records if r["mode"] == "closed_loop"
                                   and r.get("seed") == seed and r["task"] == task.name
                                   and r["tilt_deg"] == t
                                   and r["spacing_deg"] == s]) for t, s in layouts}
            echo(f"closed loop {task.name} seed {seed} ({len(grasps)} grasps): beams on the object " +
                 ", ".join(f"{t:g}/{s:g}: {v:.2f}" for (t, s), v in on.items()))
    return {
        "what": "fraction of the 8 ToF beams (axis rays) whose nearest hit within "
                "tof.no_target_beyond_mm is each class, at settled preset grasps along each task",
        "positions_per_task": positions,
        "seeds": [int(x) for x in seeds],
        "layouts": [{"tilt_deg": t, "spacing_deg": s,
                     "module_angles_deg": [t + s * (k - 1.5) for k in range(4)],
                     "collision_geometry_unchanged": collision_geometry_unchanged(t, s)}
                    for t, s in layouts],
        "tasks": [{"name": k.name, **k.description} for k in tasks],
        "summary": _summaries(records, layouts),
        "grasps": records,
    }


def _record(mode, t, s, task, i, xy, g, cats, dist) -> dict:
    return {"mode": mode, "tilt_deg": t, "spacing_deg": s, "task": task.name,
            "shape": "box" if isinstance(task.scenario.object.shape, Box) else "cylinder",
            "position": i, "xy": [float(v) for v in xy],
            "object_xytheta": [float(v) for v in g[1]], "pads_touching": int(g[2]),
            "settle_slide_mm": 1000.0 * g[3],
            "ends": [str(c) for c in cats],
            "distance_mm": [float(v) * 1000.0 if np.isfinite(v) else None for v in dist],
            "on_object": float(np.mean(cats == "object"))}


def _summaries(records, layouts) -> dict:
    out = {}
    for mode in ("fixed", "follows", "closed_loop"):
        for t, s in layouts:
            rs = [r for r in records if r["mode"] == mode and r["tilt_deg"] == t
                  and r["spacing_deg"] == s]
            if not rs:
                continue
            key = f"{mode} tilt={t:g} spacing={s:g}"
            groups = {"all": rs, "default_task": [r for r in rs if r["task"] == "default"],
                      "generalization_cylinders": [r for r in rs if r["task"] != "default"
                                                   and r["shape"] == "cylinder"],
                      "generalization_boxes": [r for r in rs if r["shape"] == "box"]}
            out[key] = {g: _summary([np.array(r["ends"]) for r in v])
                        for g, v in groups.items() if v}
            out[key]["all"]["grasps_with_both_pads_touching"] = int(
                sum(r["pads_touching"] == 2 for r in rs))
            out[key]["all"]["settle_slide_mm_max"] = float(max(r["settle_slide_mm"] for r in rs))
    return out
