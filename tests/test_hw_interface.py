"""The hardware interface Diagram on its own: ports, decoding, the stale-status rule (memq://)."""

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from drake_hand.emulation.rig import DrakeLcmAdapter
from drake_hand.hardware.config import HardwareConfig
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t
from drake_hand.station.hardware_interface import (
    FAULT_FLAGS,
    HARDWARE_ONLY_PORTS,
    MakeHardwareInterface,
    describe_status,
    status_state,
)
from drake_hand.station.station import MakeHandStation


def port_names(system):
    ins = {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}
    outs = {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}
    return ins, outs


def test_same_hand_ports_as_simulated_station(scenario):
    sim_in, sim_out = port_names(MakeHandStation(scenario))
    hw = MakeHandStation(scenario, hardware=True, lcm=DrakeLcm("memq://"))
    assert hw.get_name() == "hand_station"
    hw_in, hw_out = port_names(hw)
    hand = lambda names: {n for n in names if n.startswith("hand.")}
    assert hw_in == hand(sim_in) == {"hand.motor_position_command", "hand.brake_command",
                                     "hand.motor_current_factor"}
    assert hand(hw_out) - set(HARDWARE_ONLY_PORTS) == hand(sim_out)
    assert not any(n.startswith("sim.") for n in hw_in | hw_out)
    for name in hand(sim_out):
        assert hw.GetOutputPort(name).size() == MakeHandStation(scenario).GetOutputPort(name).size()
    assert hw.GetOutputPort("hand.fault_flags").size() == len(FAULT_FLAGS)


class Rig:
    def __init__(self, scenario, **cfg):
        self.cfg = HardwareConfig(**cfg)
        self.lcm = DrakeLcm("memq://")
        self.station = MakeHardwareInterface(scenario, lcm=self.lcm, hardware_config=self.cfg)
        self.sim = Simulator(self.station)
        self.ctx = self.sim.get_mutable_context()
        self.commands = []
        self.bus = DrakeLcmAdapter(self.lcm)  # python handlers are safe with the LcmPump
        self.bus.subscribe(self.cfg.command_channel,
                           lambda ch, d: self.commands.append(hand_command_t.decode(d)))
        self.command([0.0, 0.0], [1] * 6)
        self.sim.Initialize()

    def command(self, motor, brakes):
        self.station.GetInputPort("hand.motor_position_command").FixValue(self.ctx, motor)
        self.station.GetInputPort("hand.brake_command").FixValue(self.ctx, brakes)

    def status(self, utime, motor=(0.5, 0.6), joints=(0.1,) * 6, brakes=(1,) * 6,
               board_fresh=True, servo_fresh=(True, True)):
        m = hand_status_t()
        m.utime = utime
        m.joint_position = list(joints)
        m.motor_position = list(motor)
        m.tof_range_mm = [10, 20, 30, 40, 50, 60, 70, 255]
        m.tof_status = [0] * 7 + [7]
        m.brake_state = [bool(b) for b in brakes]
        m.board_fresh = board_fresh
        m.servo_fresh = list(servo_fresh)
        m.command_clamped = [False, True]
        self.bus.publish(self.cfg.status_channel, m.encode())

    def advance(self, dt):
        self.sim.AdvanceTo(self.ctx.get_time() + dt)

    def out(self, name):
        return np.array(self.station.GetOutputPort(name).Eval(self.ctx))


def test_decodes_status_and_encodes_commands(scenario):
    r = Rig(scenario)
    r.advance(0.1)
    assert r.out("hand.status_stale")[0] == 1 and np.isinf(r.out("hand.status_age")[0])
    assert r.commands and all(np.isnan(c.motor_position).all() and all(c.brake)
                              for c in r.commands)  # no status yet: driver rejects, stays safe
    r.command([1.0, 2.0], [0, 1, 0, 1, 0, 1])
    r.status(1000)
    r.advance(0.1)
    np.testing.assert_allclose(r.out("hand.joint_position_measured"), 0.1)
    np.testing.assert_allclose(r.out("hand.motor_position_measured"), [0.5, 0.6])
    np.testing.assert_allclose(r.out("hand.tof_range_measured"), [10, 20, 30, 40, 50, 60, 70, 255])
    np.testing.assert_allclose(r.out("hand.tof_status"), [0] * 7 + [7])
    assert r.out("hand.status_stale")[0] == 0 and r.out("hand.command_held")[0] == 0
    assert 0.05 < r.out("hand.status_age")[0] < 0.11
    flags = dict(zip(FAULT_FLAGS, r.out("hand.fault_flags")))
    assert flags["command_clamped_right"] == 1 and flags["status_stale"] == 0
    assert sum(flags.values()) == 1
    r.commands.clear()
    r.advance(0.05)
    np.testing.assert_allclose(r.commands[-1].motor_position, [1.0, 2.0])
    assert list(r.commands[-1].brake) == [False, True, False, True, False, True]
    assert list(r.commands[-1].motor_current_factor) == [1.0, 1.0]  # unconnected: nominal
    r.station.GetInputPort("hand.motor_current_factor").FixValue(r.ctx, [2.0, float("nan")])
    r.advance(0.05)
    assert list(r.commands[-1].motor_current_factor) == [2.0, 1.0]
    assert "fresh" in describe_status(r.station, r.ctx)


def test_stale_status_holds_motors_and_engages_brakes(scenario):
    r = Rig(scenario, status_max_age=0.2)
    r.command([3.0, 4.0], [0] * 6)
    r.station.GetInputPort("hand.motor_current_factor").FixValue(r.ctx, [2.0, 2.0])
    for k in range(5):
        r.status(1000 + k, motor=(0.5 + 0.1 * k, 0.6))
        r.advance(1 / 30)
    assert r.out("hand.status_stale")[0] == 0
    r.advance(0.3)  # no more status
    assert r.out("hand.status_stale")[0] == 1
    assert r.out("hand.status_age")[0] > 0.2
    assert r.out("hand.command_held")[0] == 1
    np.testing.assert_allclose(r.out("hw.motor_position_commanded"), [0.9, 0.6])
    np.testing.assert_allclose(r.out("hw.brake_commanded"), 1)
    last = r.commands[-1]
    np.testing.assert_allclose(last.motor_position, [0.9, 0.6])
    assert all(last.brake) and list(last.motor_current_factor) == [1.0, 1.0]
    s = status_state(r.station, r.ctx)
    assert s["stale"] and s["command_held"] and "status_stale" in s["faults"]
    assert "STALE" in describe_status(r.station, r.ctx)
    r.status(2000, motor=(0.9, 0.6))  # status resumes: commands pass through again
    r.advance(0.05)
    assert r.out("hand.status_stale")[0] == 0
    np.testing.assert_allclose(r.commands[-1].motor_position, [3.0, 4.0])
    assert not any(r.commands[-1].brake)


@pytest.mark.parametrize("source,flag", [
    (dict(board_fresh=False), "board_stale"),
    (dict(servo_fresh=(True, False)), "servo_right_not_responding"),
    (dict(servo_fresh=(False, True)), "servo_left_not_responding")])
def test_any_stale_source_holds_motors_and_engages_brakes(scenario, source, flag):
    """Status still flowing, but the board (or a servo) behind it is stale: the controller's
    goals must not pass (seen before: command_held 0, brakes released)."""
    r = Rig(scenario, status_max_age=0.2)
    r.command([3.0, 4.0], [0] * 6)
    r.station.GetInputPort("hand.motor_current_factor").FixValue(r.ctx, [2.0, 2.0])
    for k in range(3):
        r.status(1000 + k, motor=(0.5, 0.6))
        r.advance(1 / 30)
    assert r.out("hand.command_held")[0] == 0
    for k in range(3):
        r.status(2000 + k, motor=(0.7, 0.8), **source)
        r.advance(1 / 30)
    assert r.out("hand.status_stale")[0] == 0  # the status itself is fresh
    assert r.out("hand.command_held")[0] == 1
    np.testing.assert_allclose(r.commands[-1].motor_position, [0.7, 0.8])
    assert all(r.commands[-1].brake)
    flags = dict(zip(FAULT_FLAGS, r.out("hand.fault_flags")))
    assert flags[flag] == 1 and flags["status_stale"] == 0
    s = status_state(r.station, r.ctx)
    assert s["command_held"] and flag in s["faults"]
    assert "held" in describe_status(r.station, r.ctx)
    r.status(3000, motor=(0.7, 0.8))  # every source fresh again: commands pass
    r.advance(0.05)
    assert r.out("hand.command_held")[0] == 0
    np.testing.assert_allclose(r.commands[-1].motor_position, [3.0, 4.0])


def test_bad_pump_name_raises(scenario):
    with pytest.raises(ValueError, match="lcm_pump"):
        MakeHardwareInterface(scenario, lcm=DrakeLcm("memq://"), lcm_pump="nope")


def test_teleop_sliders_drive_simulated_station(scenario):
    from pydrake.geometry import Meshcat

    from drake_hand.experiments.teleop import BRAKE_SLIDERS, MOTOR_SLIDERS, run_teleop

    meshcat = Meshcat()
    seen = []

    def on_step(t):
        if not seen:  # first chunk: move the left motor, release left_j0
            meshcat.SetSliderValue(MOTOR_SLIDERS[0], 0.8)
            meshcat.SetSliderValue(BRAKE_SLIDERS[0], 0.0)
        seen.append(t)

    r = run_teleop(scenario, meshcat, duration=1.5, realtime_rate=0.0, on_step=on_step,
                   echo=lambda s: None)
    assert abs(r["time"] - 1.5) < 1e-9
    assert r["hand.motor_position_measured"][0] > 0.5
    assert r["hand.joint_position_measured"][0] > 0.5
    assert np.all(np.abs(r["hand.joint_position_measured"][1:]) < 0.02)


def test_teleop_on_hardware_interface_shows_stale(scenario):
    from pydrake.geometry import Meshcat

    from drake_hand.experiments.teleop import run_teleop

    lines = []
    r = run_teleop(scenario, Meshcat(), hardware=True, duration=0.3, realtime_rate=0.0,
                   lcm=DrakeLcm("memq://"), hardware_config=HardwareConfig(),
                   echo=lines.append, print_period=0.1)
    assert any("STALE" in line for line in lines)
    assert r["station"].GetOutputPort("hand.status_stale").Eval(r["context"])[0] == 1


def test_replay_cli_and_log_helpers(scenario, tmp_path):
    from typer.testing import CliRunner

    from drake_hand.cli import app
    from drake_hand.experiments.replay import read_status_log, write_status_log

    msgs = []
    for k in range(20):
        m = hand_status_t()
        m.utime = 1_000_000 + k * 33_333
        m.joint_position = [0.01 * k] + [0.0] * 5
        m.tof_range_mm = [255] * 8
        msgs.append(m)
    path = tmp_path / "s.lcmlog"
    assert write_status_log(path, msgs) == 20
    log = read_status_log(path)
    np.testing.assert_allclose(log.times[-1], 19 * 0.033333, atol=1e-6)
    pytest.importorskip("drake_hand.estimation.particle_filter",
                        reason="the estimator is not available yet")
    html = tmp_path / "r.html"
    res = CliRunner().invoke(app, ["replay", str(path), "--html", str(html), "--sensing",
                                   "tactile"])
    assert res.exit_code == 0, res.output
    assert "replayed 20 messages" in res.output and html.stat().st_size > 10_000
    res = CliRunner().invoke(app, ["replay", str(tmp_path / "missing.lcmlog")])
    assert res.exit_code == 1 and "not found" in res.output


def test_emulate_cli_sim_physics_runs(tmp_path):
    from typer.testing import CliRunner

    from drake_hand.cli import app

    res = CliRunner().invoke(app, ["emulate", "--duration", "0.5", "--html",
                                   str(tmp_path / "e.html")])
    assert res.exit_code == 0, res.output
    assert "dynamixel port: /dev/pts/" in res.output and "board port:" in res.output
    assert (tmp_path / "e.html").stat().st_size > 10_000
