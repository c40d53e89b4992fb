"""End to end in one process: emulated servos + board driven by the simulated station's physics,
the real HandDriver (dynamixel-sdk over ptys), and the hardware-interface Diagram, all on one
DrakeLcm("memq://"). The driver and the interface Simulator are stepped from the test thread."""

import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_hand.emulation.rig import EmulatedRig
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t
from drake_hand.station.hardware_interface import MakeHardwareInterface, status_state


class EndToEnd:
    def __init__(self, scenario, tmp_path, estimator=None):
        self.rig = EmulatedRig(scenario, tmp_path / "dev")
        self.hand, self.cfg, self.physics = self.rig.hand, self.rig.cfg, self.rig.physics
        self.lcm, self.bus, self.driver = self.rig.lcm, self.rig.bus, self.rig.driver
        self.statuses, self.commands = [], []
        self.bus.subscribe(self.cfg.status_channel, lambda ch, d: self.statuses.append(d))
        self.bus.subscribe(self.cfg.command_channel,
                           lambda ch, d: self.commands.append(hand_command_t.decode(d)))
        b = DiagramBuilder()
        self.station = b.AddSystem(MakeHardwareInterface(scenario, lcm=self.lcm,
                                                         hardware_config=self.cfg))
        self.estimator = None
        if estimator:
            from drake_hand.experiments.wiring import add_estimator

            self.estimator = add_estimator(b, scenario, self.station)
        self.diagram = b.Build()
        self.sim = Simulator(self.diagram)
        self.root = self.sim.get_mutable_context()
        self.ctx = self.station.GetMyMutableContextFromRoot(self.root)
        self.command([0.0, 0.0], [1] * 6)
        self.sim.Initialize()
        self.t0 = time.monotonic()
        self.driver_running = True

    def close(self):
        self.rig.close()

    def command(self, motor, brakes):
        self.station.GetInputPort("hand.motor_position_command").FixValue(self.ctx, motor)
        self.station.GetInputPort("hand.brake_command").FixValue(self.ctx, brakes)

    def out(self, name):
        return np.array(self.station.GetOutputPort(name).Eval(self.ctx))

    def run(self, seconds, until=None):
        """Driver step + interface AdvanceTo(wall time) at ~30 Hz; True once ``until()``."""
        return self.rig.run_paced(
            seconds, lambda: self.sim.AdvanceTo(max(self.root.get_time(),
                                                    time.monotonic() - self.t0)),
            until, step_driver=self.driver_running)


@pytest.fixture
def e2e(scenario, tmp_path):
    rig = EndToEnd(scenario, tmp_path)
    yield rig
    rig.close()


def test_command_round_trip_through_emulated_physics(e2e):
    assert e2e.run(2.0, until=lambda: e2e.out("hand.status_stale")[0] == 0)
    brakes = [0, 1, 1, 1, 1, 1]  # release left_j0 only
    # 0.5 rad flexes left_j0 by 0.62 rad, short of the cylinder at its initial pose; it takes
    # 1 s at the servos' 0.5 rad/s profile velocity, the rest of the budget is margin for load.
    e2e.command([0.5, 0.0], brakes)
    ok = e2e.run(15.0, until=lambda: (
        abs(e2e.out("hand.motor_position_measured")[0] - 0.5) < 0.03
        and e2e.out("hand.joint_position_measured")[0] > 0.58
        and list(e2e.out("hw.brake_state")) == brakes))
    e2e.run(0.5)  # settle
    q = e2e.out("hand.joint_position_measured")
    assert ok, (q, e2e.out("hand.motor_position_measured"), e2e.out("hw.brake_state"))
    # only the released joint moved (r_spool / r0 = 1.25 rad per motor rad)
    assert np.all(np.abs(q[1:]) < 0.02), q
    np.testing.assert_allclose(q, e2e.physics.joint_angles(), atol=0.05)
    assert e2e.hand.board.brakes == tuple(brakes)
    assert e2e.out("hand.status_stale")[0] == 0 and e2e.out("hand.command_held")[0] == 0
    assert not e2e.driver.safe_state
    last = hand_status_t.decode(e2e.statuses[-1])
    assert not last.safe_state and last.board_fresh and all(last.servo_fresh)
    # the ToF readings come from the simulated station (left finger beams see the right finger
    # / object, some may be 255 = no target), and they are integers in 0..255
    tof = e2e.out("hand.tof_range_measured")
    assert tof.shape == (8,) and np.all((tof >= 0) & (tof <= 255))


def test_stale_status_stops_motion(e2e):
    assert e2e.run(2.0, until=lambda: e2e.out("hand.status_stale")[0] == 0)
    e2e.command([3.0, 0.0], [0, 1, 1, 1, 1, 1])
    assert e2e.run(3.0, until=lambda: e2e.out("hand.motor_position_measured")[0] > 0.4)
    # 1) the driver stops entirely: the interface flags stale and sends hold + all brakes
    e2e.driver_running = False
    assert e2e.run(1.0, until=lambda: e2e.out("hand.status_stale")[0] == 1)
    e2e.run(0.1)
    held = e2e.out("hand.motor_position_measured")
    assert e2e.out("hand.command_held")[0] == 1
    assert e2e.out("hand.status_age")[0] > 0.2
    np.testing.assert_allclose(e2e.out("hw.motor_position_commanded"), held)
    last = e2e.commands[-1]
    assert all(last.brake)
    np.testing.assert_allclose(last.motor_position, held)
    s = status_state(e2e.station, e2e.ctx)
    assert s["stale"] and "status_stale" in s["faults"]
    # 2) the driver runs again but its status never arrives: it obeys the held command, so
    # the physical brakes engage and the motor stops short of the 3.0 rad still requested
    e2e.driver.publish_status = lambda: None
    e2e.driver_running = True
    assert e2e.run(2.0, until=lambda: e2e.hand.board.brakes == (1,) * 6)
    e2e.run(0.8)
    assert e2e.out("hand.status_stale")[0] == 1
    motor = e2e.physics.motor_angles()
    assert abs(motor[0] - held[0]) < 0.1 and motor[0] < 2.0, (motor, held)
    q_before = e2e.physics.joint_angles()
    e2e.run(0.5)
    np.testing.assert_allclose(e2e.physics.joint_angles(), q_before, atol=1e-3)


def _estimator_available():
    try:
        import drake_hand.estimation.particle_filter  # noqa: F401
        return True
    except ImportError:
        return False


@pytest.mark.skipif(not _estimator_available(),
                    reason="drake_hand.estimation.particle_filter does not import yet")
def test_replayed_log_matches_live_estimate(scenario, tmp_path):
    from drake_hand.experiments.replay import (
        read_status_log,
        replay_log,
        write_status_log,
    )

    scenario.estimator.num_particles = 200
    rig = EndToEnd(scenario, tmp_path, estimator=True)
    try:
        assert rig.run(2.0, until=lambda: rig.out("hand.status_stale")[0] == 0)
        rig.statuses.clear()
        rig.command([0.5, 0.0], [0, 1, 1, 1, 1, 1])
        rig.run(2.5)
        # a loaded machine steps the driver less often: go on until enough statuses came
        assert rig.run(10.0, until=lambda: len(rig.statuses) > 30), len(rig.statuses)
        rig.driver_running = False  # freeze the status stream; let the filter settle on it
        rig.run(0.3)
        est_ctx = rig.estimator.GetMyContextFromRoot(rig.root)
        live = np.array(rig.estimator.GetOutputPort("object_pose_estimated").Eval(est_ctx))
        logged = list(rig.statuses)
    finally:
        rig.close()
    path = tmp_path / "status.lcmlog"
    n = write_status_log(path, [(hand_status_t.decode(d).utime, d) for d in logged])
    log = read_status_log(path)
    assert len(log.messages) == n == len(logged) > 30
    np.testing.assert_allclose(log.array("joint_position")[-1],
                               hand_status_t.decode(logged[-1]).joint_position)
    r = replay_log(scenario, path)
    assert r["estimates"].shape == (n, 3)
    np.testing.assert_allclose(r["estimates"][-1][:2], live[:2], atol=0.005)
    # The same log with every second status carrying the board report of the one before (its
    # readings, its report time: board_age grown by the time between them), as when the board
    # reports at half the status rate: the replayed filter weighs each report once.
    msgs = [hand_status_t.decode(d) for d in logged]
    for prev, m in zip(msgs[0::2], msgs[1::2]):
        m.joint_position, m.tof_range_mm = prev.joint_position, prev.tof_range_mm
        m.board_age = prev.board_age + (m.utime - prev.utime) * 1e-6
    halved = tmp_path / "halved.lcmlog"
    write_status_log(halved, [(m.utime, m.encode()) for m in msgs])
    once = r["estimator"].get_state(r["context"])
    r2 = replay_log(scenario, halved)
    st = r2["estimator"].get_state(r2["context"])
    assert st.step + st.repeated_samples == once.step + once.repeated_samples
    assert st.repeated_samples >= once.repeated_samples + len(msgs) // 3, (
        st.repeated_samples, once.repeated_samples, len(msgs))
