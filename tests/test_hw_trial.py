"""The trial Diagram on the (emulated) hardware, in one process on one DrakeLcm("memq://"):

emulated servos + board driven by the simulated station's physics (SimulatedHandPhysics, its own
thread), the real HandDriver (stepped from the test thread), and
build_trial_diagram(hardware=True): the estimator and the controller on the LCM interface,
advanced to the wall clock between driver steps (as tests/test_hw_end_to_end.py does).
"""

import time

import numpy as np
import pytest

from drake_hand.emulation.rig import EmulatedRig
from drake_hand.emulation.servo_emulator import counts_to_rad
from drake_hand.station.brakes import StationSimulator


class HardwareTrial:
    def __init__(self, scenario, tmp_path, build: bool = True, decisions: str = "realtime"):
        from drake_hand.experiments.trial import build_trial_diagram

        self.rig = EmulatedRig(scenario, tmp_path / "dev")
        self.hand, self.cfg, self.physics = self.rig.hand, self.rig.cfg, self.rig.physics
        self.lcm, self.driver = self.rig.lcm, self.rig.driver
        if not build:
            return
        self.parts = build_trial_diagram(scenario, hardware=True, lcm=self.lcm,
                                         decisions=decisions)
        self.sim = StationSimulator(self.parts.diagram, scenario)
        self.sim.initialize()
        self.t0 = time.monotonic()
        self.driver_running = True
        self.log = []  # (t, estimate, motor command, servo goals, stale, ranges)

    def close(self):
        if hasattr(self, "parts"):
            self.parts.controller.close()
        self.rig.close()

    def out(self, name):
        return np.array(self.parts.diagram.GetOutputPort(name).Eval(self.sim.context))

    def servo_goals(self):
        return np.array([counts_to_rad(self.hand.servos.servos[i].get("goal_position"))
                         for i in self.cfg.servo_ids])

    def run(self, seconds, until=None):
        return self.rig.run_paced(seconds, self._advance, until, step_driver=self.driver_running)

    def _advance(self):
        self.sim.advance_to(max(self.sim.context.get_time(), time.monotonic() - self.t0))
        self.log.append((self.sim.context.get_time(),
                         self.out("estimator.object_pose_estimated"),
                         self.out("controller.motor_position_command"),
                         self.servo_goals(), self.out("hand.status_stale")[0],
                         self.out("hand.tof_range_measured")))

@pytest.fixture
def hw_trial(scenario, tmp_path):
    scenario.estimator.sensing = "proximity"
    scenario.estimator.num_particles = 200
    rig = HardwareTrial(scenario, tmp_path)
    yield rig
    rig.close()


def test_hardware_trial_diagram(hw_trial, scenario):
    rig = hw_trial
    names = {rig.parts.diagram.get_output_port(i).get_name()
             for i in range(rig.parts.diagram.num_output_ports())}
    assert not [n for n in names if n.startswith("sim.")], sorted(names)
    assert {"hand.joint_position_measured", "hand.tof_range_measured", "hand.status_stale",
            "estimator.object_pose_estimated", "controller.diagnostics"} <= names
    assert rig.run(2.0, until=lambda: rig.out("hand.status_stale")[0] == 0)

    # the approach starts (stage 0 at 0.2 s): run until the servo goals follow the commands
    def moving():
        cmd = rig.out("controller.motor_position_command")
        return np.abs(cmd).max() > 0.3 and np.abs(rig.servo_goals()).max() > 0.3
    assert rig.run(4.0, until=moving), rig.log[-1]
    rig.run(2.5)  # the distal joints curl: some beams see the other finger / the object
    # (on a loaded machine the loop is stepped less often and the curl takes longer)
    assert rig.run(10.0, until=lambda: rig.out("hand.tof_range_measured").min() < 255)
    cmd = rig.out("controller.motor_position_command")
    # the driver sends the interface's command (motor_directions 1, zero offsets 0: servo rad =
    # motor rad); the controller ramps, so allow one status period of lag
    np.testing.assert_allclose(rig.servo_goals(), cmd, atol=0.15)
    assert not rig.driver.safe_state
    # the estimator gets the joints and the ranges over LCM (not zeros), and keeps the object
    # near its initial pose while the fingers approach; the measured joints trail the physics
    # by the status path's latency, which a loaded machine stretches: wait for a status that
    # matches
    def joints_match():
        return np.allclose(rig.out("hand.joint_position_measured"), rig.physics.joint_angles(),
                           rtol=1e-7, atol=0.05)
    assert rig.run(2.0, until=joints_match), (rig.out("hand.joint_position_measured"),
                                              rig.physics.joint_angles())
    q = rig.out("hand.joint_position_measured")
    assert np.abs(q).max() > 0.05, q
    tof = np.array([row[5] for row in rig.log])
    assert tof.shape[1] == 8 and np.all((tof >= 0) & (tof <= 255))
    assert tof.min() < 255, "no ToF reading with a target arrived over LCM"
    for t, est, *_ in rig.log:
        assert np.linalg.norm(est[:2] - np.asarray(scenario.object.initial_xy)) < 0.015, (t, est)
    np.testing.assert_allclose(rig.physics.object_pose()[:2], scenario.object.initial_xy,
                               atol=0.005)

    # the driver stops: the status goes stale and the interface holds (all brakes, motors held)
    rig.driver_running = False
    assert rig.run(1.0, until=lambda: rig.out("hand.status_stale")[0] == 1)
    rig.run(0.1)
    assert rig.out("hand.status_stale")[0] == 1
    assert rig.out("hand.command_held")[0] == 1
    np.testing.assert_array_equal(rig.out("hw.brake_commanded"), np.ones(6))
    np.testing.assert_allclose(rig.out("hw.motor_position_commanded"),
                               rig.out("hand.motor_position_measured"))


def test_run_hardware_trial(scenario, tmp_path):
    """`drake-hand trial --hardware`'s loop (run_hardware_trial), the driver stepped in it."""
    from drake_hand.experiments.trial import run_hardware_trial

    scenario.estimator.num_particles = 200
    rig = HardwareTrial(scenario, tmp_path, build=False)
    lines = []
    try:
        rig.rig.wait_for_driver(tries=20)  # the driver publishes its status from its steps
        r = run_hardware_trial(scenario, rig.lcm, duration=2.0, echo=lines.append,
                               on_step=rig.rig.step)
        goals = rig.servo_goals()
    finally:
        rig.close()
    assert r["time"] == pytest.approx(2.0)
    assert len(lines) >= 4 and all(line.startswith("t=") for line in lines), lines
    assert "STALE" not in lines[-1], lines
    est = np.array(r["estimates"])
    assert np.all(np.linalg.norm(est[:, 1:3] - scenario.object.initial_xy, axis=1) < 0.015)
    assert np.abs(goals).max() > 0.3, goals  # the approach's first stage reached the servos
    # every 30 Hz update either used a board report it had not used or was skipped and counted
    assert 55 <= r["estimator_updates"] + r["estimator_repeated_samples"] <= 61, r
    assert r["estimator_updates"] >= 30, r


def test_emulated_hardware_loop_moves_the_object(scenario, tmp_path):
    """The whole loop with no hand: emulated servos and board (the station's physics), the real
    driver over ptys, and the trial Diagram on LCM with the controller on its own schedule,
    through the approach, contact and the first MPPI decisions: the true object comes at least
    10 mm closer to the goal and the estimate follows it (at least 5 mm closer)."""
    from drake_hand.experiments.trial import run_emulated_hardware_trial

    scenario.estimator.sensing = "proximity"
    scenario.estimator.num_particles = 500
    scenario.controller.rollout_processes = 2  # the default: both cores, none in this process
    lines = []
    r = run_emulated_hardware_trial(scenario, tmp_path / "dev", duration=90.0,
                                    echo=lines.append, stop_after_progress=0.010)
    assert r["t_contact"] > 0, lines[-5:]  # MPPI took over
    assert r["progress_mm"] >= 10.0, (r["progress_mm"], lines[-5:])
    phases = [row[1] for row in r["controller"]]
    assert 2 in phases  # decisions ran (PHASE_MPPI), while the Diagram kept the wall clock
    assert r["time"] < 90.0
    assert r["world"] == {} and r["seeds"]["trial"] is None  # the nominal world, unseeded
    # The estimate (from what the driver published) follows the object toward the goal; at a
    # fast slide it may lag the truth by more than a centimetre, so compare progress, not pose.
    goal = np.asarray(scenario.object.goal_xy)
    start = np.linalg.norm(np.asarray(scenario.object.initial_xy) - goal)
    est_xy = np.array(r["estimates"])[-1, 1:3]
    assert start - np.linalg.norm(est_xy - goal) >= 0.005, (est_xy, r["progress_mm"])


def test_physics_records_the_object_at_every_brake_step(scenario):
    """`drain_object_path` returns the object's ground truth at every 10 ms brake-update step
    since the last call, with the simulated time, and empties the record."""
    from drake_hand.emulation.sim_physics import SimulatedHandPhysics

    physics = SimulatedHandPhysics(scenario)
    physics.drain_object_path()
    physics.step(0.1)
    path = physics.drain_object_path()
    np.testing.assert_allclose(path[:, 0], np.arange(1, 11) * 0.01, atol=1e-9)
    np.testing.assert_allclose(path[:, 1:], np.tile(physics.object_pose()[:2], (10, 1)),
                               atol=1e-4)  # the object rests in place
    assert physics.drain_object_path().shape == (0, 3)
