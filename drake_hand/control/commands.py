"""`drake-hand bench mppi`, and a small closed-loop harness (station + controller with the
ground-truth object pose, i.e. fiducial-like) used by the benchmark, tests and scripts."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer


class ClosedLoop:
    """Station + HybridMPPIController; object_pose_estimated <- sim.object_pose (ground truth).

    `initial=(q6, motors2, obj_xytheta)` starts mid-task (controller in the MPPI phase)."""

    def __init__(self, scenario, controller=None, initial=None, **controller_kwargs):
        from pydrake.systems.framework import DiagramBuilder

        from drake_hand.control.controller import HybridMPPIController
        from drake_hand.station.brakes import StationSimulator
        from drake_hand.station.station import MakeHandStation

        b = DiagramBuilder()
        self.station = b.AddSystem(MakeHandStation(scenario))
        if controller is None:
            controller_kwargs.setdefault("skip_approach", initial is not None)
            controller = HybridMPPIController(scenario, **controller_kwargs)
        self.controller = b.AddSystem(controller)
        st, c = self.station, self.controller
        b.Connect(st.GetOutputPort("hand.joint_position_measured"),
                  c.GetInputPort("joint_position_measured"))
        b.Connect(st.GetOutputPort("hand.motor_position_measured"),
                  c.GetInputPort("motor_position_measured"))
        b.Connect(st.GetOutputPort("sim.object_pose"), c.GetInputPort("object_pose_estimated"))
        b.Connect(c.GetOutputPort("motor_position_command"),
                  st.GetInputPort("hand.motor_position_command"))
        b.Connect(c.GetOutputPort("brake_command"), st.GetInputPort("hand.brake_command"))
        self.diagram = b.Build()
        self.scenario = scenario
        self.sim = StationSimulator(self.diagram, scenario)
        if initial is not None:
            set_station_state(self.sim, scenario, *initial)
        self.sim.initialize()

    def out(self, name):
        return np.array(self.station.GetOutputPort(name).Eval(self.sim.station_context()))

    def diagnostics(self):
        return np.array(self.controller.GetOutputPort("diagnostics").Eval(
            self.controller.GetMyContextFromRoot(self.sim.context)))

    def goal_distance(self) -> float:
        return float(np.linalg.norm(self.out("sim.object_pose")[:2]
                                    - np.asarray(self.scenario.object.goal_xy)))

    def tips_in_contact(self) -> int:
        cr = self.station.GetOutputPort("sim.contact_results").Eval(self.sim.station_context())
        return count_tip_contacts(self.sim.plant, cr)

    def advance(self, dt, callback=None):
        self.sim.advance_to(self.sim.context.get_time() + dt, callback)

    def close(self):
        self.controller.close()


def count_tip_contacts(plant, contact_results) -> int:
    obj = plant.GetBodyByName("object").index()
    tips = {plant.GetBodyByName(n).index() for n in ("left_tip", "right_tip")}
    found = set()
    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        a, b = info.bodyA_index(), info.bodyB_index()
        if a == obj and b in tips:
            found.add(b)
        elif b == obj and a in tips:
            found.add(a)
    return len(found)


def set_station_state(sim, scenario, q6, motors, obj_xytheta) -> None:
    """Sets the station plant's joints, motors and object pose (at rest) before initialize()."""
    from drake_hand.station.plant import JOINT_NAMES, MOTOR_NAMES, object_pose

    plant, pc = sim.plant, sim.plant_context()
    for n, v in zip(JOINT_NAMES, q6):
        plant.GetJointByName(n).set_angle(pc, float(v))
    for n, v in zip(MOTOR_NAMES, motors):
        plant.GetJointByName(n).set_angle(pc, float(v))
    body = plant.GetBodyByName("object")
    x, y, th = obj_xytheta
    plant.SetFreeBodyPose(pc, body, object_pose(scenario, (x, y), th))
    plant.SetVelocities(pc, np.zeros(plant.num_velocities()))


def settle_grasp(scenario, q6, motors, obj_xytheta, duration=0.6):
    """Runs the station with all brakes on from a constructed state; returns the settled
    (q6, motors, obj) as measured/true (a realistic mid-task start)."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_hand.station.brakes import StationSimulator
    from drake_hand.station.station import MakeHandStation

    b = DiagramBuilder()
    st = b.AddSystem(MakeHandStation(scenario))
    mo = b.AddSystem(ConstantVectorSource(np.asarray(motors, float)))
    br = b.AddSystem(ConstantVectorSource(np.ones(6)))
    b.Connect(mo.get_output_port(), st.GetInputPort("hand.motor_position_command"))
    b.Connect(br.get_output_port(), st.GetInputPort("hand.brake_command"))
    d = b.Build()
    sim = StationSimulator(d, scenario)
    set_station_state(sim, scenario, q6, motors, obj_xytheta)
    sim.initialize()
    sim.advance_to(duration)
    ctx = sim.station_context()
    ev = lambda n: np.array(st.GetOutputPort(n).Eval(ctx))  # noqa: E731
    pc = sim.plant_context()
    from drake_hand.station.plant import JOINT_NAMES
    q = np.array([sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])
    return q, ev("hand.motor_position_measured"), ev("sim.object_pose")


def mid_task_state(scenario, xy=(0.0, 0.045), squeeze=0.003):
    """A realistic mid-task state: the preset-grasp construction at `xy` (both pads pressing
    `squeeze` into the cylinder), tendons taut, settled in the station for 0.6 s."""
    from drake_hand.control.grasp import motor_angles_for, preset_grasp

    q = preset_grasp(scenario, xy=xy, squeeze=squeeze)
    m = motor_angles_for(scenario, q)
    return settle_grasp(scenario, q, m, (xy[0], xy[1], 0.0))


def rollout_fidelity(scenario, rollouts, start, actions_and_configs, period=None):
    """Predicted vs station object displacement over one control period for the same start
    state and action; returns a list of dicts (mm)."""
    from drake_hand.control.rollout import BRAKE_CONFIGS

    period = period or 1.0 / scenario.controller.rate_hz
    q, m, obj = start
    n = max(1, int(round(period / rollouts.step_duration)))
    out = []
    for k, dm in actions_and_configs:
        x0 = rollouts.start_state(q, m, obj)
        acts = np.tile(m + np.asarray(dm), (n, 1))[None]
        _, xy = rollouts.run(x0, np.array([k]), acts)
        pred = (xy[0, -1] - obj[:2]) * 1e3
        st = _station_step(scenario, start, m + np.asarray(dm), BRAKE_CONFIGS[k], period)
        true = (st[:2] - obj[:2]) * 1e3
        out.append({"config": int(k), "dmotor": list(map(float, dm)),
                    "station_dxy_mm": true.tolist(), "rollout_dxy_mm": pred.tolist(),
                    "error_mm": float(np.linalg.norm(pred - true))})
    return out


def _station_step(scenario, start, motor, brakes, duration):
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_hand.station.brakes import StationSimulator
    from drake_hand.station.station import MakeHandStation

    b = DiagramBuilder()
    st = b.AddSystem(MakeHandStation(scenario))
    mo = b.AddSystem(ConstantVectorSource(np.asarray(motor, float)))
    br = b.AddSystem(ConstantVectorSource(np.asarray(brakes, float)))
    b.Connect(mo.get_output_port(), st.GetInputPort("hand.motor_position_command"))
    b.Connect(br.get_output_port(), st.GetInputPort("hand.brake_command"))
    sim = StationSimulator(b.Build(), scenario)
    set_station_state(sim, scenario, *start)
    sim.initialize()
    sim.advance_to(duration)
    return np.array(st.GetOutputPort("sim.object_pose").Eval(sim.station_context()))


def bench_mppi(scenario, repeats: int = 5, workers: Optional[int] = None) -> dict:
    from drake_hand.cli_util import machine_info
    from drake_hand.control.controller import DIAG_DECISION_MS, HybridMPPIController
    from drake_hand.control.rollout import RolloutEngine

    start = mid_task_state(scenario)
    pool = RolloutEngine(scenario, workers=workers)
    try:
        fid = rollout_fidelity(scenario, pool, start,
                               [(4, (0.1, 0.0)), (4, (0.0, 0.1)), (0, (0.1, -0.05)),
                                (8, (-0.05, 0.1))])
        ctrl = HybridMPPIController(scenario, rollouts=pool, skip_approach=True)
        ctx = ctrl.CreateDefaultContext()
        ctrl.GetInputPort("joint_position_measured").FixValue(ctx, start[0])
        ctrl.GetInputPort("motor_position_measured").FixValue(ctx, start[1])
        ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, start[2])
        state = ctx.get_mutable_state()
        ms = []
        for _ in range(repeats + 1):
            t0 = time.perf_counter()
            ctrl._update(ctx, state)  # one decision (the periodic unrestricted update)
            ms.append((time.perf_counter() - t0) * 1e3)
        ms = ms[1:]  # the first call warms up the workers
        diag = np.array(ctrl.GetOutputPort("diagnostics").Eval(ctx))
        return {
            "decision_ms_median": float(np.median(ms)),
            "decision_ms_p95": float(np.percentile(ms, 95)),
            "decision_ms_all": ms,
            "controller_reported_ms_last": float(diag[DIAG_DECISION_MS]),
            "samples": scenario.controller.samples,
            "horizon": scenario.controller.horizon,
            "horizon_step_s": pool.step_duration,
            "rollout_time_step_s": pool.time_step,
            "plant_steps_per_rollout": pool.substeps * scenario.controller.horizon,
            "rollouts_per_decision": scenario.controller.samples // 9 * 9 + 9,
            "workers": pool.workers,
            "start_state": {"q": start[0].tolist(), "motors": start[1].tolist(),
                            "object": start[2].tolist()},
            "rollout_vs_station": fid,
            "rollout_displacement_error_mm_median": float(np.median([f["error_mm"] for f in fid])),
            "rollout_displacement_error_mm_max": float(np.max([f["error_mm"] for f in fid])),
            "machine": machine_info(),
        }
    finally:
        pool.close()


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @bench_app.command("mppi")
    def mppi(
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write results here."),
        repeats: int = typer.Option(5, help="Timed decisions."),
        workers: Optional[int] = typer.Option(None, help="Rollout threads (default: scenario)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML."),
        rollout_time_step: Optional[float] = typer.Option(
            None, help="Rollout plant time step (s; default: the scenario's)."),
    ):
        """Time one hybrid-MPPI decision (297 x 10) from a mid-task grasp; rollout fidelity."""
        from drake_hand.cli_util import load_scenario_or_exit, write_json

        s = load_scenario_or_exit(scenario)
        if rollout_time_step is not None:
            s.controller.rollout_time_step = rollout_time_step
        r = bench_mppi(s, repeats=repeats, workers=workers)
        typer.echo(f"decision median {r['decision_ms_median']:.0f} ms, p95 "
                   f"{r['decision_ms_p95']:.0f} ms ({r['samples']} x {r['horizon']}, "
                   f"dt {r['rollout_time_step_s']} s, {r['workers']} workers); rollout vs "
                   f"station displacement error median "
                   f"{r['rollout_displacement_error_mm_median']:.1f} mm")
        write_json(json_out, r)
