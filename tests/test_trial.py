"""The trial Diagram (station + estimator + controller), `drake-hand trial`, metrics and report."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pydrake.systems.framework import DiagramBuilder, EventStatus

from drake_hand.experiments.metrics import TrialSeries, goal_errors, summarize
from drake_hand.experiments.trial import build_trial_diagram

DOCUMENTED = ("hand.motor_position_command", "hand.brake_command")
DOCUMENTED_OUT = ("hand.joint_position_measured", "hand.tof_range_measured",
                  "hand.motor_position_measured", "sim.object_pose",
                  "sim.query_object", "sim.contact_results", "sim.tof_range_true",
                  "sim.plant_state", "estimator.object_pose_estimated",
                  "estimator.object_pose_covariance", "estimator.particles",
                  "estimator.rejected_readings", "controller.diagnostics")


def output_names(system) -> set[str]:
    return {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}


def sim_inputs(parts) -> list[tuple[str, str]]:
    """(reader input, station sim.* output) for every connection from a sim.* port."""
    out = []
    for (reader, i), (source, o) in parts.diagram.connection_map().items():
        name = source.get_output_port(o).get_name()
        if source is parts.station and name.startswith("sim."):
            out.append((f"{reader.get_name()}.{reader.get_input_port(i).get_name()}", name))
    return out


@pytest.mark.parametrize("sensing", ["proximity", "fiducial"])
def test_trial_diagram_ports_and_no_ground_truth(scenario, sensing):
    scenario.estimator.sensing = sensing
    scenario.estimator.num_particles = 100
    parts = build_trial_diagram(scenario)
    names = output_names(parts.diagram)
    missing = [n for n in DOCUMENTED_OUT if n not in names]
    assert not missing, (missing, sorted(names))
    # every station output is exported under its own name; the station's inputs are driven by
    # the controller, so the trial Diagram has no inputs
    assert output_names(parts.station) <= names
    assert parts.diagram.num_input_ports() == 0
    assert all(parts.station.HasInputPort(n) for n in DOCUMENTED)
    expected = ([("estimator.object_pose_true", "sim.object_pose")]
                if sensing == "fiducial" else [])
    assert sim_inputs(parts) == expected
    # the controller reads only the station's hand.* ports and the estimate
    readers = {(r.get_name(), r.get_input_port(i).get_name()): (s.get_name(),
                                                              s.get_output_port(o).get_name())
               for (r, i), (s, o) in parts.diagram.connection_map().items()}
    ctl = {k[1]: v for k, v in readers.items() if k[0] == "controller"}
    assert ctl == {
        "joint_position_measured": ("hand_station", "hand.joint_position_measured"),
        "motor_position_measured": ("hand_station", "hand.motor_position_measured"),
        "object_pose_estimated": ("estimator", "object_pose_estimated")}


@pytest.mark.parametrize("motion_model", ["replay", "controller"])
def test_estimator_motion_model_source(scenario, motion_model):
    """By default the estimator replays the measured joints; `estimator.motion_model:
    controller` feeds it the MPPI's predicted displacement instead."""
    scenario.estimator.num_particles = 100
    scenario.estimator.motion_model = motion_model
    parts = build_trial_diagram(scenario)
    feeds = {(r.get_name(), r.get_input_port(i).get_name()): s.get_name()
             for (r, i), (s, o) in parts.diagram.connection_map().items()}
    wired = ("estimator", "predicted_object_displacement") in feeds
    assert wired == (motion_model == "controller")


def test_trial_diagram_meshcat_layers(scenario):
    from pydrake.geometry import Meshcat

    scenario.estimator.num_particles = 100
    meshcat = Meshcat()
    parts = build_trial_diagram(scenario, meshcat=meshcat)
    for name in ("estimator_visualizer", "controller_visualizer"):
        assert parts.diagram.HasSubsystemNamed(name), name
    for path in ("/drake/estimator/object", "/drake/estimator/particles/p0",
                 "/drake/controller/free/left_j0", "/drake/controller/braked/right_j2"):
        assert meshcat.HasPath(path), path
    # the controller layer's joint positions: straight fingers at x = -/+ b, y increasing
    vis = parts.diagram.GetSubsystemByName("controller_visualizer")
    xy = vis.joint_positions(np.zeros(6))
    assert np.all(xy[:3, 0] < 0) and np.all(xy[3:, 0] > 0)
    assert np.all(np.diff(xy[:3, 1]) > 0) and np.all(np.diff(xy[3:, 1]) > 0)


def test_hardware_fiducial_is_refused(scenario):
    scenario.estimator.sensing = "fiducial"
    with pytest.raises(ValueError, match="fiducial"):
        build_trial_diagram(scenario, hardware=True)


def test_trial_command_json(tmp_path):
    out = tmp_path / "t.json"
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "trial", "--sensing", "fiducial",
                        "--duration", "4", "--json", str(out)],
                       capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(out.read_text())
    for key in ("sensing", "seed", "success", "avg_pose_error_mm", "final_goal_distance_mm",
                "final_horizontal_error_mm", "execution_time_s", "wall_time_s",
                "real_time_factor", "decision_ms_median", "series", "seeds", "seed_set",
                "scenario_hash", "machine", "world"):
        assert key in d, key
    assert set(d["machine"]) >= {"cpu", "cpu_family", "cpu_mhz", "cpu_cache", "cores", "python",
                                 "drake", "numpy", "git_commit"}
    assert len(d["scenario_hash"]) == 64 and d["world"] == {}
    q = np.asarray(d["series"]["joint_position"])
    assert q.shape == (len(d["series"]["t"]), 6) and np.all(np.isfinite(q))
    assert np.ptp(q, axis=0).max() > 0.1  # the approach curls the fingers
    assert d["seed_set"] == "scenario"  # no --seed: the scenario's own seeds
    assert d["seeds"]["estimator"] == 1 and d["seeds"]["tof"] == 0
    assert d["sensing"] == "fiducial" and d["avg_pose_error_mm"] is None
    assert d["success"] is False  # 4 s is the approach only
    assert d["decision_ms_median"] is None
    s = d["series"]
    assert set(s["config"]) == {-1} and set(s["decision_ms"]) == {0.0}  # no MPPI yet
    assert len(s["t"]) == len(s["true_xy"]) == len(s["est_xy"]) >= 40
    assert s["t"][-1] == pytest.approx(4.0)
    # the object has not moved far from its initial pose and fiducial tracks it
    np.testing.assert_allclose(s["true_xy"][0], [-0.045, 0.045], atol=0.003)
    err = np.linalg.norm(np.subtract(s["est_xy"], s["true_xy"]), axis=1)
    assert err[-1] < 0.005
    assert d["final_horizontal_error_mm"] == pytest.approx(
        abs(s["true_xy"][-1][0] - 0.045) * 1e3, abs=1e-6)
    assert "success" in r.stdout and "avg pose error     n/a" in r.stdout


# ---------------------------------------------------------------------------- metrics
GOAL = (0.045, 0.045)


def test_goal_errors_success_on_x_alone():
    # 0.5 mm from the goal along x, 7 mm along y: the paper counts this as a success
    horiz, planar = goal_errors([0.0445, 0.052], GOAL, "x")
    assert horiz == pytest.approx(0.0005)
    assert planar == pytest.approx(np.hypot(0.0005, 0.007))
    h2, p2 = goal_errors([0.0445, 0.052], GOAL, "xy")
    assert h2 == pytest.approx(planar) and p2 == pytest.approx(planar)
    # vectorized over samples
    h, p = goal_errors(np.array([[0.0, 0.045], [0.045, 0.05]]), GOAL)
    np.testing.assert_allclose(h, [0.045, 0.0])
    np.testing.assert_allclose(p, [0.045, 0.005])


def _series(errors_before, errors_after, final_true=(0.0445, 0.052)):
    s = TrialSeries()
    n0 = len(errors_before)
    for k, e in enumerate(list(errors_before) + list(errors_after)):
        t = 0.1 * k
        true = (-0.045 + 0.001 * k, 0.045) if k < n0 + len(errors_after) - 1 else final_true
        s.append(t, true, (true[0] + e, true[1]), (0.001, 0.001), k >= n0)
    return s


def test_summarize_error_after_first_contact_only():
    s = _series([0.05] * 10, [0.002, 0.004, 0.006])  # contact at t = 1.0 s (sample 10)
    r = summarize(s, GOAL, first_contact_time=1.0, success_time=1.2, sensing="proximity")
    assert r["success"] is True
    assert r["avg_pose_error_mm"] == pytest.approx(4.0)  # not polluted by the 50 mm before
    assert r["final_horizontal_error_mm"] == pytest.approx(0.5)
    assert r["final_goal_distance_mm"] == pytest.approx(np.hypot(0.5, 7.0))
    assert r["execution_time_s"] == pytest.approx(0.2)
    assert r["first_contact_time_s"] == 1.0


def test_summarize_failure_fiducial_and_no_contact():
    s = _series([0.05] * 10, [0.002] * 5, final_true=(0.02, 0.045))
    r = summarize(s, GOAL, 1.0, None, "fiducial")
    assert r["success"] is False and r["avg_pose_error_mm"] is None
    assert r["execution_time_s"] == pytest.approx(0.4)  # to the end of the trial
    assert r["final_horizontal_error_mm"] == pytest.approx(25.0)
    r = summarize(s, GOAL, None, None, "proximity")
    assert r["avg_pose_error_mm"] is None and r["execution_time_s"] is None
    assert r["first_contact_time_s"] is None


# ---------------------------------------------------------------------------- the goal monitor
def test_goal_monitor_catches_an_object_that_passes_the_goal_between_samples():
    """An object moving 0.3 m/s along x, sampled by a 2 ms zero-order hold as the plant's
    steps: it passes the goal's 1 mm band (x in (3.5, 5.5) mm) between the trial's 0.1 s
    samples (x = -10, 20 mm), and the monitor stops the simulator at the first step inside it."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
    from pydrake.trajectories import PiecewisePolynomial

    from drake_hand.experiments.trial import goal_reached_monitor

    builder = DiagramBuilder()
    motion = PiecewisePolynomial.FirstOrderHold(
        [0.0, 1.0], np.array([[-0.010, 0.290], [GOAL[1]] * 2, [0.0, 0.0]]))
    source = builder.AddSystem(TrajectorySource(motion))
    hold = builder.AddSystem(ZeroOrderHold(0.002, 3))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    builder.ExportOutput(hold.get_output_port(), "sim.object_pose")
    diagram = builder.Build()
    port = diagram.GetOutputPort("sim.object_pose")
    goal = (0.0045, GOAL[1])

    sampled = Simulator(diagram)
    sampled.Initialize()
    for k in range(1, 4):  # without the monitor the 0.1 s samples never see the band
        sampled.AdvanceTo(0.1 * k)
        assert goal_errors(port.Eval(sampled.get_context())[:2], goal)[0] > 0.001

    sim = Simulator(diagram)
    sim.set_monitor(goal_reached_monitor(diagram, port, goal, "x", 0.001))
    sim.Initialize()
    status = sim.AdvanceTo(0.3)
    assert status.reason() == status.ReturnReason.kReachedTerminationCondition
    x = port.Eval(sim.get_context())[0]
    assert abs(x - goal[0]) < 0.001
    # the first step inside the band: at the end of the step to t the hold shows
    # x(t - 2 ms) = -10 mm + 0.3 m/s (t - 2 ms), and the step before showed x(t - 4 ms)
    t = sim.get_context().get_time()
    assert x == pytest.approx(-0.010 + 0.3 * (t - 0.002))
    assert abs(-0.010 + 0.3 * (t - 0.004) - goal[0]) > 0.001


def test_station_simulator_stops_where_the_monitor_ends_the_run(scenario, harness_factory):
    """`StationSimulator.advance_to` returns False at the plant step at which a monitor
    reported termination (here: the first step at or after 53 ms), and True otherwise."""
    h = harness_factory(scenario)
    sim = h.sim.simulator
    sim.set_monitor(lambda ctx: EventStatus.ReachedTermination(h.diagram, "test")
                    if ctx.get_time() >= 0.053 else EventStatus.DidNothing())
    assert h.sim.advance_to(0.1) is False
    assert h.sim.context.get_time() == pytest.approx(0.054)  # plant steps of 2 ms
    sim.clear_monitor()
    assert h.sim.advance_to(0.1) is True
    assert h.sim.context.get_time() == pytest.approx(0.1)
