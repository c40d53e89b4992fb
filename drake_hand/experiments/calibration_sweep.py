"""`drake-hand calibrate`: the ToF calibration sweep run through the station's `hand.*` ports,
on the simulated station, on the emulated hardware or on the hand, and its fit.

The sweep is the one `estimation/calibration.py` fits: each finger from open to 1.2x its preset
grasp along the grasp's direction (`calibration_joint_angles`), on a `steps` x `steps` grid
walked in snake order. Each configuration is reached by the approach's brake sequence (one
joint of each finger free at a time, `brake_sequence_to`), then held with every brake engaged
while the readings are recorded. The fit takes the *measured* joint angles and ToF ranges of
the hold (a real hand does not reach the commanded angles exactly; the fit does not need it
to), sampled at the ToF rate; samples taken while any source is stale (the status, the board
or a servo: the interface holds the hand, `hand.command_held`) are not used.

With no object in the hand the beams end on the palm plate, the other finger or the table, so
their distances are known from the hand's geometry; that is what the fit compares them with.
In simulation the object is put where no beam reaches it (`OUT_OF_REACH_XY`).
"""

from __future__ import annotations

import dataclasses as dc
import textwrap
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_hand.estimation.calibration import (ToFCalibration, calibration_joint_angles,
                                               fit_tof_calibration)
from drake_hand.estimation.particle_filter import same_sample
from drake_hand.experiments.seeds import CALIBRATION_TOF_OFFSET
from drake_hand.hand.grasp import brake_sequence_to
from drake_hand.scenario import Scenario
from drake_hand.sensing.tof_system import NUM_BEAMS
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.scripted import add_schedule
from drake_hand.station.station import MakeHandStation
from drake_hand.station.world import sample_world, station_scenario

__all__ = ["SweepPlan", "SweepRecord", "CalibrationRun", "sweep_plan", "run_calibration_sweep",
           "simulated_sensors", "simulated_calibration", "calibrate_simulated",
           "calibrate_emulated", "calibrate_hardware", "calibration_yaml", "OUT_OF_REACH_XY"]

STAGE_SETTLE_S = 0.25  # s after each brake-sequence stage's motor move (no object: no load)
HOLD_S = 0.5  # s each configuration is held with every brake engaged
READ_AFTER_S = 0.2  # s into the hold before readings are used (the last ToF sample settles)
# The object's (x, y) in simulated sweeps: a corner of the table, beyond every beam's range from
# any configuration of the sweep (m).
OUT_OF_REACH_XY = (0.27, 0.25)
KINEMATIC_REPEATS = 3  # readings per configuration of `simulated_calibration`


@dc.dataclass
class SweepPlan:
    """The sweep's schedule: `times` (K,) s, `motors` (K, 2) rad, `brakes` (K, 6) 0/1 (a
    zero-order hold), `holds` (M, 2) the [start, end) s of each configuration's reading window,
    `joint_angles` (M, 6) rad the configurations commanded, `duration` s."""

    times: np.ndarray
    motors: np.ndarray
    brakes: np.ndarray
    holds: np.ndarray
    joint_angles: np.ndarray
    duration: float


def sweep_plan(scenario: Scenario, steps: int = 7, start: float = 0.2) -> SweepPlan:
    """The schedule of a `steps` x `steps` sweep, starting from the open hand at `start` s."""
    if steps < 2:
        raise ValueError(f"steps = {steps!r}: the sweep needs at least 2 per finger")
    grid = calibration_joint_angles(scenario, steps).reshape(steps, steps, 6)
    order = [grid[i, j if i % 2 == 0 else steps - 1 - j] for i in range(steps)
             for j in range(steps)]
    v = scenario.servo.profile_velocity
    times, motors, brakes, holds = [0.0], [np.zeros(2)], [np.ones(6)], []
    t, q, m = float(start), np.zeros(6), np.zeros(2)
    for q_next in order:
        for m_next, b in brake_sequence_to(scenario, q_next, q_start=q):
            times.append(t)
            motors.append(np.asarray(m_next, float))
            brakes.append(np.asarray(b, float))
            t += float(np.max(np.abs(m_next - m))) / v + STAGE_SETTLE_S
            m = np.asarray(m_next, float)
        times.append(t)
        motors.append(m)
        brakes.append(np.ones(6))
        holds.append((t + READ_AFTER_S, t + HOLD_S))
        t += HOLD_S
        q = q_next
    return SweepPlan(np.array(times), np.array(motors), np.array(brakes), np.array(holds),
                     np.array(order), t)


@dc.dataclass
class SweepRecord:
    """What the sweep measured: per sample (ToF rate) in the holds, `joint_angles` (K, 6) rad,
    `readings_mm` (K, 8), `configuration` (K,) its index in the plan; `stale_samples` the
    samples of the holds left out because a source was stale (hardware: the interface held
    the hand); `repeated_samples` those left out because they carried the board report of the
    sample before (hardware: statuses and samples are not in step with the board's reports,
    so a report can be read twice; each is fitted once); `report_time` (K,) when the driver
    received each kept sample's board report (s, driver clock; NaN in simulation)."""

    joint_angles: np.ndarray
    readings_mm: np.ndarray
    configuration: np.ndarray
    stale_samples: int
    repeated_samples: int = 0
    report_time: np.ndarray | None = None


def run_calibration_sweep(scenario: Scenario, plan: SweepPlan, hardware: bool = False,
                          lcm=None, hardware_config=None, on_step=None, on_start=None,
                          step: float = 1.0 / 30.0) -> SweepRecord:
    """Runs `plan` on the station built from `scenario` (simulated, or with `hardware` the LCM
    interface to a running driver, paced by the wall clock; `on_start()` once as the clock
    starts, `on_step()` before each advance, e.g. an in-process driver's step) and returns the
    held samples."""
    b = DiagramBuilder()
    station = b.AddSystem(MakeHandStation(scenario, hardware=hardware, lcm=lcm,
                                          hardware_config=hardware_config))
    add_schedule(b, station, plan.times, plan.motors, plan.brakes)
    period = 1.0 / scenario.tof.rate_hz
    names = ["hand.joint_position_measured", "hand.tof_range_measured"]
    if hardware:
        names.append("hand.command_held")  # any source stale: the status, the board, a servo
        names.append("hw.board_report_time")  # which board report a sample carries
    loggers = [LogVectorOutput(station.GetOutputPort(n), b, period) for n in names]
    sim = StationSimulator(b.Build(), scenario)
    sim.initialize()
    if hardware:
        if on_start is not None:
            on_start()
        for _ in sim.advance_with_wall_clock(plan.duration, on_step, step):
            pass
    else:
        sim.advance_to(plan.duration)
    logs = [lg.FindLog(sim.context) for lg in loggers]
    t = logs[0].sample_times()
    inside = (t[:, None] >= plan.holds[None, :, 0]) & (t[:, None] < plan.holds[None, :, 1])
    used = inside.any(axis=1)
    stale = np.zeros_like(used)
    repeated = np.zeros_like(used)
    report = np.full(len(t), np.nan)
    if hardware:
        stale = logs[2].data()[0] > 0.5
        report = logs[3].data()[0]
        repeated[1:] = same_sample(report[:-1], report[1:], period)
    keep = used & ~stale & ~repeated
    return SweepRecord(logs[0].data().T[keep], logs[1].data().T[keep],
                       np.argmax(inside, axis=1)[keep], int(np.sum(used & stale)),
                       int(np.sum(used & ~stale & repeated)), report[keep])


def simulated_calibration(model: Scenario, sensing: Scenario, seed: int) -> ToFCalibration:
    """`estimator.calibration: sweep`: the calibration of the simulated sensors of `sensing`
    (the station's scenario) from the sweep's configurations (`calibration_joint_angles`, 13
    x 13) set directly, with no physics, each read `KINEMATIC_REPEATS` times by the sensors'
    ray caster and noise model (noise from `seed`) with no object in reach; fitted with the
    filter's model `model` at the joints as the station's encoders read them (with `sensing`'s
    `encoders.offset_deg`, unquantized). The quick stand-in, before each trial, for the sweep
    through the station (`calibrate_simulated`)."""
    from drake_hand.experiments.bench import GraspData
    from drake_hand.sensing.encoders import joint_encoder_offsets

    qs = calibration_joint_angles(model)
    data = GraspData(sensing)
    rng = np.random.default_rng([int(seed), 0xCA11B])
    pose = np.array([*OUT_OF_REACH_XY, 0.0])
    z = np.array([data.readings(q, pose, rng) for q in qs for _ in range(KINEMATIC_REPEATS)])
    measured = qs + joint_encoder_offsets(sensing.encoders)
    return fit_tof_calibration(model, np.repeat(measured, KINEMATIC_REPEATS, axis=0), z)


@dc.dataclass
class CalibrationRun:
    """A sweep and its fit: `calibration`, `record`, `plan`; `truth` the simulated sensors'
    own offsets (mm, 8) and cone (deg) when the station is simulated (None on the hand);
    `wall_s` the sweep's wall time."""

    calibration: ToFCalibration
    record: SweepRecord
    plan: SweepPlan
    truth: dict | None
    wall_s: float

    def summary(self) -> dict:
        """The JSON record: the fit, what it rests on and, in simulation, its errors."""
        c = self.calibration
        out = {"tof_offset_mm": c.offset_mm, "cone_half_angle_deg": c.cone_half_angle_deg,
               "readings_used_per_sensor": c.used, "samples": int(len(self.record.readings_mm)),
               "stale_samples_dropped": self.record.stale_samples,
               "repeated_samples_dropped": self.record.repeated_samples,
               "configurations": int(len(self.plan.joint_angles)),
               "sweep_duration_s": self.plan.duration, "wall_s": self.wall_s,
               "sensors_with_few_readings": c.thin_sensors(),
               "lack_of_fit_f": c.lack_of_fit_f, "lack_of_fit_p": c.lack_of_fit_p,
               "sensors_the_model_does_not_fit": c.misfit_sensors(),
               "cone_cost": {f"{k:g}": v for k, v in c.cost.items()}, "truth": self.truth}
        if self.truth is not None:
            e = np.asarray(c.offset_mm) - np.asarray(self.truth["tof_offset_mm"])
            out["offset_error_mm_rms"] = float(np.sqrt(np.mean(e ** 2)))
            out["offset_error_mm_max"] = float(np.max(np.abs(e)))
            out["cone_error_deg"] = c.cone_half_angle_deg - self.truth["cone_half_angle_deg"]
        return out


def simulated_sensors(scenario: Scenario, seed: int) -> Scenario:
    """The station's scenario of a simulated sweep: the world that trial `seed` draws
    (`sample_world`), its own ToF noise stream, the object out of reach."""
    s = station_scenario(scenario, sample_world(scenario.world, seed))
    s.tof.seed = CALIBRATION_TOF_OFFSET + int(seed)
    s.object.initial_xy = list(OUT_OF_REACH_XY)
    s.object.initial_theta = 0.0
    return s


def sensor_truth(sensors: Scenario) -> dict:
    """The simulated sensors' own offsets (mm, 8) and cone (deg) that a fit should find."""
    t = sensors.tof
    return {"tof_offset_mm": [float(v) for v in (t.offset_mm or [0.0] * NUM_BEAMS)],
            "cone_half_angle_deg": float(t.cone_half_angle_deg if t.cone_rays > 1 else 0.0)}


def _fit(scenario, record, plan, truth, wall0) -> CalibrationRun:
    if len(record.readings_mm) == 0:
        raise RuntimeError("the calibration sweep recorded no fresh sample")
    cal = fit_tof_calibration(scenario, record.joint_angles, record.readings_mm)
    return CalibrationRun(cal, record, plan, truth, time.monotonic() - wall0)


def calibrate_simulated(scenario: Scenario, seed: int = 0, steps: int = 7) -> CalibrationRun:
    """The sweep on the simulated station whose sensors trial `seed` draws (the scenario's
    `world:`), fitted with the filter's model of `scenario`."""
    wall0 = time.monotonic()
    sensors = simulated_sensors(scenario, seed)
    plan = sweep_plan(scenario, steps)
    return _fit(scenario, run_calibration_sweep(sensors, plan), plan, sensor_truth(sensors), wall0)


def calibrate_emulated(scenario: Scenario, link_dir, seed: int = 0, steps: int = 7,
                       faults=(), echo=print) -> CalibrationRun:
    """The sweep through the whole hardware path with no hand (`EmulatedRig`: emulated servos
    and board moved by the simulated station with trial `seed`'s sensors, the real driver,
    LCM memq://), fitted from what the driver published. `faults` (emulation.faults.Fault)
    are injected, their start times counted from the sweep's start."""
    from drake_hand.emulation.faults import FaultSchedule
    from drake_hand.emulation.rig import EmulatedRig

    wall0 = time.monotonic()
    sensors = simulated_sensors(scenario, seed)
    plan = sweep_plan(scenario, steps)
    rig = EmulatedRig(scenario, link_dir, physics_scenario=sensors)
    try:
        rig.wait_for_driver()
        schedule = FaultSchedule(rig.hand, list(faults), echo=echo)
        try:
            record = run_calibration_sweep(scenario, plan, hardware=True, lcm=rig.lcm,
                                           hardware_config=rig.cfg, on_step=rig.step,
                                           on_start=schedule.start)
        finally:
            schedule.stop()
    finally:
        rig.close()
    return _fit(scenario, record, plan, sensor_truth(sensors), wall0)


def calibrate_hardware(scenario: Scenario, lcm, hardware_config=None,
                       steps: int = 7) -> CalibrationRun:
    """The sweep on the hand through a running driver (LCM `lcm`, a DrakeLcm); the object
    must be out of the hand."""
    from drake_hand.scenario import load_hardware_config
    from drake_hand.station.hardware_interface import wait_for_status

    wall0 = time.monotonic()
    cfg = hardware_config or load_hardware_config(None)
    if not wait_for_status(lcm, cfg.status_channel, timeout=5.0):
        raise RuntimeError(f"no {cfg.status_channel} from the driver within 5 s "
                           "(is `drake-hand driver` running?)")
    plan = sweep_plan(scenario, steps)
    record = run_calibration_sweep(scenario, plan, hardware=True, lcm=lcm, hardware_config=cfg)
    return _fit(scenario, record, plan, None, wall0)


def calibration_yaml(cal: ToFCalibration, header: str = "") -> str:
    """The calibration as scenario overrides (the `estimator:` fields it sets), for
    `--calibration FILE` or to paste into a scenario."""
    lines = [f"# {line}" for line in header.splitlines()]
    lines += [f"# sensor {j + 1}: offset from {cal.used[j]} readings only (not calibrated if 0)"
              for j in cal.thin_sensors()]
    if misfit := cal.misfit_warning():
        lines += ["# " + line for line in textwrap.wrap("Warning: " + misfit, 96)]
    lines += ["estimator:",
              "  tof_offset_mm: [" + ", ".join(f"{v:.2f}" for v in cal.offset_mm) + "]",
              f"  cone_half_angle_deg: {cal.cone_half_angle_deg:.2f}"]
    return "\n".join(lines) + "\n"
