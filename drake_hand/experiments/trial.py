"""The paper's trial: station + particle filter + hybrid MPPI in one Diagram, run to the goal.

`build_trial_diagram` assembles the one Diagram (simulated or hardware station, estimator,
controller, Meshcat layers); `run_trial` runs it: approach to the preset grasp, then MPPI, until
the object's ground truth is within the success distance of the goal or 60 s have passed since
first contact, recording estimate and ground truth for the metrics. The success test runs at
every simulator step (`goal_reached_monitor`), as the paper's rule reads: an object that passes
through the 1 mm band between two of the 0.1 s samples has reached the goal.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import logging
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder, EventStatus

from drake_hand.control.controller import PHASE_MPPI, make_controller
from drake_hand.experiments.calibration_sweep import simulated_calibration
from drake_hand.experiments.machine import machine_info, scenario_hash
from drake_hand.experiments.metrics import TrialSeries, goal_errors, summarize
from drake_hand.experiments.seeds import classify, seed_streams
from drake_hand.experiments.wiring import add_trial_systems
from drake_hand.scenario import Scenario, ScenarioError
from drake_hand.scheduling import lower_thread_priority
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.station import MakeHandStation
from drake_hand.station.world import sample_world, station_scenario

log = logging.getLogger(__name__)

SAMPLE_PERIOD = 0.1  # s between recorded samples and progress updates


@dc.dataclass
class TrialParts:
    diagram: object
    station: object
    estimator: object
    controller: object
    hardware: bool


def calibrated_model(scenario: Scenario, simulated: Scenario, hardware: bool,
                     seed: int = 0) -> Scenario:
    """The models' scenario; with `estimator.calibration` "sweep" or "oracle", a copy whose
    filter takes a ToF calibration of the simulated station's sensors: "sweep" fits one from
    the calibration sweep read by those sensors with no object in the hand (the readings' noise
    from `seed`); "oracle" takes their drawn cone (half-angle, rays) and per-sensor offsets, as
    an exact calibration would give them (an upper bound)."""
    mode = scenario.estimator.calibration
    if mode == "none":
        return scenario
    if hardware:
        raise ScenarioError(f"estimator.calibration = {mode!r} reads the simulated world's "
                            "sensors; on the hand set estimator.tof_offset_mm and "
                            "estimator.cone_half_angle_deg from a calibration instead")
    if mode == "sweep":
        calibration = simulated_calibration(scenario, simulated, seed)
        if misfit := calibration.misfit_warning():
            log.warning("calibration sweep: %s", misfit)
        return calibration.apply(scenario)
    model = copy.deepcopy(scenario)
    e, t = model.estimator, simulated.tof
    e.cone_half_angle_deg, e.cone_rays = t.cone_half_angle_deg, t.cone_rays
    e.tof_offset_mm = list(t.offset_mm)
    return model


def build_trial_diagram(scenario: Scenario, meshcat=None, hardware: bool = False,
                        lcm=None, world: dict | None = None,
                        decisions: str = "inline") -> TrialParts:
    """The one Diagram: station -> estimator -> controller -> station.

    Exported ports follow "{system}.{signal}": the station's `hand.*` (and `sim.*` in
    simulation), `estimator.object_pose_estimated`, `estimator.object_pose_covariance`,
    `estimator.particles`, `estimator.rejected_readings`, `controller.diagnostics`.
    With `meshcat`, the station's layers (hand, true object green, goal red, beams) plus the
    estimator's (estimate blue, particles orange: "estimator_visualizer") and the controller's
    (free joints magenta: "controller_visualizer") are drawn, all animated in recordings.
    `decisions` is where the controller's decisions run (control/controller.py: "inline",
    "concurrent", "realtime").
    """
    builder = DiagramBuilder()
    simulated = station_scenario(scenario, world) if world and not hardware else scenario
    station = builder.AddSystem(
        MakeHandStation(simulated, meshcat=meshcat, hardware=hardware, lcm=lcm))
    model = calibrated_model(scenario, simulated, hardware, scenario.tof.seed)
    systems = add_trial_systems(builder, model, station, meshcat=meshcat,
                                controller=make_controller(model, decisions=decisions))
    estimator, controller = systems.estimator, systems.controller

    for i in range(station.num_output_ports()):
        port = station.get_output_port(i)
        builder.ExportOutput(port, port.get_name())
    for name in ("object_pose_estimated", "object_pose_covariance", "particles",
                 "rejected_readings", "effective_sample_size", "beams_on_object"):
        builder.ExportOutput(estimator.GetOutputPort(name), f"estimator.{name}")
    for name in ("diagnostics", "motor_position_command", "brake_command"):
        builder.ExportOutput(controller.GetOutputPort(name), f"controller.{name}")
    diagram = builder.Build()
    diagram.set_name("drake_hand_trial")
    return TrialParts(diagram, station, estimator, controller, hardware)


def controller_counts(diag) -> dict:
    """The controller's decision counts (`ControllerDiagnostics`): MPPI decisions, those that
    controller.realtime_deadline cut short, the fewest and the mean samples they rolled out,
    the largest rollout damping scale (controller.rollout_damping_growth), the decisions
    made with the servos' current raised (controller.push_boost) and the fingers the close
    phase stopped on their tendon tension (controller.close_contact_tension)."""
    n = int(diag.decisions)
    return {"mppi_decisions": n, "cut_decisions": int(diag.cut_decisions),
            "samples_used_min": int(diag.samples_used_min),
            "samples_used_mean": diag.samples_used_total / n if n else None,
            "rollout_damping_scale_max": float(diag.damping_scale_max),
            "push_boost_decisions": int(diag.boosted_decisions),
            "close_load_stops": int(diag.close_load_stops)}


def run_trial(scenario: Scenario, meshcat=None, progress: bool = True, seed: int | None = None,
              max_time: float | None = None, realtime: bool = False,
              decisions: str | None = None, simulation_nice: int = 0) -> dict:
    """Runs the paper's task once in simulation; returns the metrics, the time series and where
    it came from (`provenance`: machine, versions, commit, scenario hash, every seed, the
    world drawn for this seed).

    realtime=True paces the simulation by the wall clock (Simulator target real-time rate 1)
    with the controller on its own schedule, as on the hand (decisions "realtime": they run in
    the controller's worker thread and rollout processes while the simulation goes on; one not
    done at a period boundary is late, counted in `late_periods`). `decisions` overrides
    where decisions run (default: "realtime" with realtime=True, else "inline"; "concurrent"
    gives inline's results with the decision and the simulation overlapping in wall time).
    `late_decisions` counts the decisions that took longer than the control period;
    `cut_decisions` those that controller.realtime_deadline cut short (realtime only).
    With realtime=True, `realtime_lag_ms_p95` / `_max` say how far the simulated clock fell
    behind the wall clock (sampled every SAMPLE_PERIOD).

    simulation_nice > 0 raises the nice value of the thread that advances the Diagram (station
    physics, sensors, estimator) by that much once the rollout helpers run, so that on a
    shared machine the helpers get the cores first while a decision runs
    (`drake_hand.scheduling`; the thread keeps it)."""
    decision_mode = decisions or ("realtime" if realtime else "inline")
    provenance = {"scenario_hash": scenario_hash(scenario), "machine": machine_info()}
    scenario = _seeded(scenario, seed)
    world = sample_world(scenario.world, seed)
    parts = build_trial_diagram(scenario, meshcat=meshcat, world=world,
                                decisions=decision_mode)
    sim = StationSimulator(parts.diagram, scenario)
    lower_thread_priority(simulation_nice)
    if realtime:
        sim.simulator.set_target_realtime_rate(1.0)
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=15.0)
    root = sim.context
    ports = {name: parts.diagram.GetOutputPort(name) for name in (
        "sim.object_pose", "estimator.object_pose_estimated",
        "estimator.object_pose_covariance", "controller.diagnostics",
        "estimator.effective_sample_size", "estimator.beams_on_object",
        "hand.joint_position_measured")}
    goal = np.asarray(scenario.object.goal_xy)
    task = scenario.task
    series = TrialSeries()
    first_contact = None
    success_time = None
    # The progress bar's length; the trial itself ends on success, on the timeout after first
    # contact, on `max_time`, or when no contact is made within 3 approach durations.
    horizon = (max_time if max_time is not None
               else task.approach_duration + task.timeout_after_contact)
    limit = max_time if max_time is not None else np.inf

    bar = _progress_bar(horizon, progress)
    wall0 = time.perf_counter()
    sim.initialize()
    t = 0.0
    lags = []  # s, wall clock minus simulated time since the start, realtime only
    while True:
        if realtime:
            lags.append(time.perf_counter() - wall0 - t)
        truth = ports["sim.object_pose"].Eval(root)
        est = ports["estimator.object_pose_estimated"].Eval(root)
        cov = np.asarray(ports["estimator.object_pose_covariance"].Eval(root)).reshape(3, 3)
        diag = ports["controller.diagnostics"].Eval(root)
        phase = diag.phase
        if first_contact is None and diag.t_contact >= 0:
            first_contact = float(diag.t_contact)
            sim.simulator.set_monitor(goal_reached_monitor(
                parts.diagram, ports["sim.object_pose"], goal, task.success_axis,
                task.success_distance))
        series.append(t, truth[:2], est[:2], np.sqrt(np.maximum(np.diag(cov)[:2], 0)),
                      phase == PHASE_MPPI, diag.config, diag.decision_ms)
        series.append_estimator(ports["estimator.effective_sample_size"].Eval(root)[0],
                                ports["estimator.beams_on_object"].Eval(root)[0])
        series.append_joints(ports["hand.joint_position_measured"].Eval(root))
        horiz, planar = goal_errors(truth[:2], goal, task.success_axis)
        err_mm = np.linalg.norm(np.asarray(est[:2]) - truth[:2]) * 1e3
        if bar is not None:
            bar.set_postfix_str(f"goal {horiz * 1e3:5.1f} mm  est err {err_mm:4.1f} mm  "
                                f"{'MPPI' if phase == PHASE_MPPI else 'approach'}")
            bar.n = round(min(t, horizon), 1)
            bar.refresh()
        if first_contact is not None and horiz < task.success_distance:
            success_time = t
            break
        if first_contact is not None and t - first_contact >= task.timeout_after_contact:
            break
        if t >= limit or (first_contact is None and t > 3 * task.approach_duration):
            break
        t = round(t + SAMPLE_PERIOD, 9)
        if not sim.advance_to(t):  # the goal monitor ended the run: sample that step, stop
            t = sim.context.get_time()
    wall = time.perf_counter() - wall0
    parts.controller.close()  # its worker and helper processes (the Diagram may outlive it)
    if bar is not None:
        bar.close()
    result = {"sensing": scenario.estimator.sensing,
              "seed": seed if seed is not None else scenario.estimator.seed,
              "seed_set": classify([seed]) if seed is not None else "scenario",
              "seeds": _streams(scenario, seed), "world": world, "goal_xy": goal.tolist(),
              "success_axis": task.success_axis,
              "success_distance_mm": task.success_distance * 1e3,
              **provenance}
    result.update(summarize(series, goal, first_contact, success_time,
                            scenario.estimator.sensing, task.success_axis))
    result["wall_time_s"] = wall
    result["simulated_time_s"] = t
    result["real_time_factor"] = t / wall if wall > 0 else None
    decisions = np.asarray(series.decision_ms)
    decisions = decisions[decisions > 0]  # TrialSeries records 0 outside MPPI
    # one value per decision: the series samples each decision's time twice per period
    decisions = decisions[np.r_[True, np.diff(decisions) != 0]] if decisions.size else decisions
    result["decision_ms_median"] = float(np.median(decisions)) if decisions.size else None
    result["decision_ms_p95"] = (float(np.percentile(decisions, 95)) if decisions.size
                                 else None)
    period_ms = 1e3 / scenario.controller.rate_hz
    result["late_decisions"] = int(np.sum(decisions > period_ms))
    diag = ports["controller.diagnostics"].Eval(root)
    result["late_periods"] = int(diag.late_periods)
    result.update(controller_counts(diag))
    result["realtime"] = bool(realtime)
    if realtime:  # the loop samples the lag before its first break, so `lags` is not empty
        lag_ms = np.maximum(np.asarray(lags) - lags[0], 0.0) * 1e3
        result["realtime_lag_ms_p95"] = float(np.percentile(lag_ms, 95))
        result["realtime_lag_ms_max"] = float(lag_ms.max())
    result["simulation_nice"] = int(simulation_nice)
    result["decisions"] = decision_mode
    result["series"] = dc.asdict(series)
    return result


def goal_reached_monitor(system, pose_port, goal_xy, success_axis: str,
                         success_distance: float):
    """A `Simulator` monitor that ends the run at the first step whose object pose (the
    ground truth `pose_port`, [x, y, yaw] in the hand frame, m) is within `success_distance`
    (m) of `goal_xy` on `success_axis` (`goal_errors`). The station steps every
    `plant.time_step` (2 ms), so an object cannot pass the band unseen, which the 0.1 s
    samples alone allow above 20 mm/s."""
    goal = np.asarray(goal_xy, float)

    def monitor(root_context):
        xy = np.asarray(pose_port.Eval(root_context))[:2]
        if goal_errors(xy, goal, success_axis)[0] < success_distance:
            return EventStatus.ReachedTermination(system, "the object reached the goal")
        return EventStatus.DidNothing()

    return monitor


def _seeded(scenario: Scenario, seed: int | None) -> Scenario:
    """A copy whose random streams (ToF noise, estimator, controller) derive from `seed`."""
    import copy

    s = copy.deepcopy(scenario)
    if seed is not None:
        streams = seed_streams(seed)
        s.tof.seed = streams["tof"]
        s.estimator.seed = streams["estimator"]
        s.controller.seed = streams["controller"]
    return s


def _streams(seeded: Scenario, seed: int | None) -> dict:
    """The seeds a trial used, by stream, as read from its (seeded) scenario."""
    return {"trial": seed, "tof": seeded.tof.seed, "estimator": seeded.estimator.seed,
            "controller": seeded.controller.seed,
            "world": seed_streams(0 if seed is None else seed)["world"]}


def _progress_bar(total: float, enabled: bool):
    if not enabled:
        return None
    from drake_hand.experiments.progress import progress_bar

    return progress_bar(round(total, 1), desc="trial ", unit="sim s", bar_format=(
        "{desc}{percentage:3.0f}%|{bar:20}| t={n:5.1f}/{total:.0f} s [{elapsed}] {postfix}"))


def run_hardware_trial(scenario: Scenario, lcm, meshcat=None, duration: float = 120.0,
                       echo=print, on_step=None, step: float = 1.0 / 30.0,
                       report_period: float = 0.5, until=None, seed: int | None = None) -> dict:
    """Runs estimator + controller on the hardware interface in real time (no ground truth).

    The Diagram's time follows the wall clock (advanced every `step` s; `on_step()` is called
    before each advance, e.g. a test's driver.step()). Every `report_period` s a line with the
    estimate (and STATUS STALE when the interface holds the hand) goes to `echo`. Returns the
    parts, the final time, the estimates [(t, x, y, theta)] and the controller's diagnostics
    [(t, phase, last decision ms, late periods)] at each report, and the estimator's updates
    and the updates it skipped because they carried the board report it had used. The
    controller decides on its own schedule ("realtime" decisions), so the Diagram keeps the
    wall clock. The run ends
    after `duration` s, or earlier once `until()` (checked every report) is true. `seed`
    derives the estimator's and the controller's random streams as `run_trial`'s does.
    """
    scenario = _seeded(scenario, seed)
    parts = build_trial_diagram(scenario, meshcat=meshcat, hardware=True, lcm=lcm,
                                decisions="realtime")
    sim = StationSimulator(parts.diagram, scenario)
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=15.0)
    sim.initialize()
    root = sim.context
    est_port = parts.diagram.GetOutputPort("estimator.object_pose_estimated")
    stale_port = parts.diagram.GetOutputPort("hand.status_stale")
    diag_port = parts.diagram.GetOutputPort("controller.diagnostics")
    estimates, controller = [], []
    next_report = 0.0
    t = 0.0
    try:
        for t in sim.advance_with_wall_clock(duration, on_step, step):
            if t >= next_report - 1e-9:
                next_report += report_period
                est = np.asarray(est_port.Eval(root))
                estimates.append([t, *est[:3]])
                d = diag_port.Eval(root)
                controller.append([t, d.phase, d.decision_ms, d.late_periods])
                stale = stale_port.Eval(root)[0] > 0.5
                echo(f"t={t:6.1f} s  estimate ({est[0] * 1e3:6.1f}, {est[1] * 1e3:6.1f}) mm"
                     + ("  STATUS STALE: motion stopped, brakes engaged" if stale else ""))
                if until is not None and until():
                    break
    except KeyboardInterrupt:
        echo(f"interrupted at t = {t:.1f} s (the driver holds the hand once commands stop)")
    pf = parts.estimator.get_state(parts.estimator.GetMyContextFromRoot(root))
    return {"parts": parts, "sim": sim, "time": t, "estimates": estimates,
            "controller": controller, "estimator_updates": int(pf.step),
            "estimator_repeated_samples": int(pf.repeated_samples)}


PROGRESS_LINGER_S = 1.0  # s of wall clock a `stop_after_progress` run goes on after the progress


def run_emulated_hardware_trial(scenario: Scenario, link_dir, duration: float = 120.0,
                                echo=print, stop_after_progress: float | None = None,
                                physics_nice: int = 0, seed: int | None = None) -> dict:
    """The paper's task through the whole hardware path with no hand: emulated servos and board
    on pseudo-terminals moved by the simulated station's physics (its own thread), the real
    HandDriver and `run_hardware_trial`'s Diagram, in this process on LCM memq://.

    The Diagram sees only what the driver publishes; the emulator's physics is the ground truth
    that judges the run (the task's success test, as `run_trial`'s) and ends it on success, or
    `PROGRESS_LINGER_S` after the object has come `stop_after_progress` m closer to the goal (a
    shorter check; the estimate, reported every 0.5 s, has caught up with a fast slide by then).
    The success test reads the physics' object at every brake-update step (10 ms,
    `SimulatedHandPhysics.drain_object_path`), so an object passing through the goal between
    two of the driver's cycles is seen.
    Returns `run_hardware_trial`'s dict plus `success`, `goal_reached_sim_time_s` (the
    physics' simulated time of the first step within the success distance, or None),
    `goal_distance_mm` (on the task's success axis, at the end), `progress_mm` (how much
    closer to the goal the object came),
    `object_path` [(wall s, x, y)] of the true object, `t_contact` and `late_periods`.
    physics_nice: the emulator's physics thread's nice increment (`drake_hand.scheduling`).
    `seed` derives the random streams as `run_trial`'s does, and the emulator's physics is the
    world that trial `seed` draws (the scenario's `world:`; recorded as `world`), so the
    hardware path meets the same realistic world as the simulated trial."""
    from drake_hand.emulation.rig import EmulatedRig

    goal = np.asarray(scenario.object.goal_xy)
    scenario = _seeded(scenario, seed)
    world = sample_world(scenario.world, seed)
    rig = EmulatedRig(scenario, link_dir, physics_nice=physics_nice,
                      physics_scenario=station_scenario(scenario, world))
    path = []
    wall0 = time.monotonic()

    start = np.linalg.norm(np.asarray(scenario.object.initial_xy) - goal)
    progressed_at = []  # wall time at which the object first came stop_after_progress closer

    lags = []  # s, how far the emulator's physics was behind the wall clock at each check

    at_goal = []  # simulated time of the first physics step within the success distance

    def reached() -> bool:
        steps = rig.physics.drain_object_path()
        xy = rig.physics.object_pose()[:2]
        now = time.monotonic() - wall0
        path.append([now, *xy])
        lags.append(rig.physics.realtime_lag)
        if (stop_after_progress is not None and not progressed_at
                and start - np.linalg.norm(xy - goal) >= stop_after_progress):
            progressed_at.append(now)
        inside = goal_errors(steps[:, 1:], goal, scenario.task.success_axis)[0] \
            < scenario.task.success_distance
        if inside.any() and not at_goal:
            at_goal.append(float(steps[np.argmax(inside), 0]))
        if progressed_at and now >= progressed_at[0] + PROGRESS_LINGER_S:
            return True
        return bool(at_goal)

    try:
        rig.wait_for_driver()
        r = run_hardware_trial(scenario, rig.lcm, duration=duration, echo=echo,
                               on_step=rig.step, until=reached)
        diag = r["parts"].diagram.GetOutputPort("controller.diagnostics").Eval(r["sim"].context)
        r["parts"].controller.close()
    finally:
        rig.close()
    xy = np.asarray(path[-1][1:])
    r.update(success=bool(at_goal), goal_reached_sim_time_s=at_goal[0] if at_goal else None,
             progress_mm=float((start - np.linalg.norm(xy - goal)) * 1e3), object_path=path,
             late_periods=int(diag.late_periods), **controller_counts(diag),
             t_contact=float(diag.t_contact),
             physics_nice=int(physics_nice), world=world, seeds=_streams(scenario, seed),
             physics_lag_ms_max=float(max(lags) * 1e3) if lags else None,
             goal_distance_mm=float(goal_errors(xy, goal, scenario.task.success_axis)[0] * 1e3))
    return r
