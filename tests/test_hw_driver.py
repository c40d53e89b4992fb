"""Driver end to end: both emulators over ptys, the real dynamixel-sdk, LCM memq:// only."""

import time

import lcm
import numpy as np
import pytest

from drake_hand.emulation.board_emulator import BoardEmulator, angles_to_counts
from drake_hand.emulation.servo_emulator import RAD_PER_COUNT, ServoEmulator
from drake_hand.hardware.config import HardwareConfig, ServoConfig
from drake_hand.hardware.driver import HandDriver, counts_to_joint_angles
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t

SAFE = [1, 0, 1, 0, 1, 0]


@pytest.fixture
def rig(tmp_path, request):
    """Driver + emulated servos and board; `request.param` (indirect) replaces the servo
    section (default: motor limits [0, 6] rad)."""
    servos = ServoEmulator(ids=(1, 2), link_path=tmp_path / "dxl").start()
    board = BoardEmulator(link_path=tmp_path / "board").start()
    cfg = HardwareConfig(dynamixel_port=servos.path, board_port=board.path, servo_timeout_ms=50.0,
                         safe_brakes=SAFE, board_reconnect_min=0.05, board_reconnect_max=0.2)
    lc = lcm.LCM("memq://")
    servo = getattr(request, "param", ServoConfig(position_limits=[0.0, 6.0]))
    drv = HandDriver(cfg, lc, servo=servo)
    statuses = []
    lc.subscribe(cfg.status_channel, lambda ch, data: statuses.append(hand_status_t.decode(data)))
    drv.start()
    yield drv, servos, board, lc, statuses
    drv.shutdown()
    servos.stop()
    board.stop()


def command(motor=(0.0, 0.0), brakes=(0,) * 6, current_factor=(1.0, 1.0)):
    c = hand_command_t()
    c.utime = 42
    c.motor_position = [float(x) for x in motor]
    c.brake = [bool(b) for b in brakes]
    c.motor_current_factor = [float(x) for x in current_factor]
    return c.encode()


def run_for(drv, lc, seconds, cmd=None, until=None):
    """Step the driver at ~30 Hz, publishing ``cmd`` before each step if given."""
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        t0 = time.monotonic()
        if cmd is not None:
            lc.publish(drv.cfg.command_channel, cmd)
        drv.step()
        if until is not None and drv.last_status is not None and until(drv.last_status):
            return True
        time.sleep(max(0.0, 1 / 30 - (time.monotonic() - t0)))
    return False


def test_joint_angle_conversion_inverts_emulator():
    q = np.array([0.0, 0.3, 1.5, 0.1, 0.7, 1.2])
    zero, dirs = [100, 4000, 0, 2048, 5, 17], [1, -1, 1, 1, -1, 1]
    got = counts_to_joint_angles(angles_to_counts(q, zero, dirs), zero, dirs)
    np.testing.assert_allclose(got, q, atol=2 * np.pi / 4096)


def test_command_goes_out_and_status_reflects_it(rig):
    drv, servos, board, lc, statuses = rig
    q = np.array([0.4, 0.6, 0.8, 0.2, 0.3, 0.4])
    board.set_state(encoder_counts=angles_to_counts(q), tof_range_mm=[10, 20, 30, 40, 50, 60,
                                                                      70, 255],
                    tof_status=[0] * 7 + [7])
    brakes = [1, 1, 0, 0, 1, 0]
    ok = run_for(drv, lc, 3.0, command((1.0, 9.0), brakes), until=lambda s: (
        list(s.brake_state) == [bool(b) for b in brakes]
        and abs(s.motor_position[0] - 1.0) < 3e-3 and abs(s.motor_position[1] - 6.0) < 3e-3))
    assert ok, drv.last_status.__dict__ if hasattr(drv.last_status, "__dict__") else None
    s = drv.last_status
    assert board.brakes == tuple(brakes)
    assert servos.servos[1].get("goal_position") == round(1.0 / RAD_PER_COUNT)
    assert servos.servos[2].get("goal_position") == round(6.0 / RAD_PER_COUNT)  # clamped
    assert list(s.command_clamped) == [False, True]
    assert not s.safe_state and s.board_fresh and list(s.servo_fresh) == [True, True]
    np.testing.assert_allclose(s.joint_position, q, atol=2e-3)
    assert list(s.tof_range_mm) == [10, 20, 30, 40, 50, 60, 70, 255] and s.tof_status[7] == 7
    assert s.last_command_utime == 42 and s.fault_text == ""
    assert servos.servos[1].get("operating_mode") == 5


@pytest.mark.parametrize("rig", [ServoConfig(position_limits=[0.0, 6.0], current_limit=0.3,
                                            current_boost_max=2.0)], indirect=True)
def test_goal_current_factor_written_clamped_and_nominal_in_safe_state(rig):
    """With servo.current_boost_max = 2 the Current Limit register is 2 x current_limit and the
    Goal Current follows the command's factor, clamped to [1, 2] and flagged; the safe state
    and a refused (non-finite) factor leave the nominal current."""
    drv, servos, _, lc, _ = rig
    nominal, boosted = round(0.3 / 2.69e-3), round(0.6 / 2.69e-3)
    goal = lambda: [servos.servos[i].get("goal_current") for i in (1, 2)]
    assert [servos.servos[i].get("current_limit") for i in (1, 2)] == [boosted] * 2
    assert goal() == [nominal] * 2
    assert run_for(drv, lc, 1.0, command(current_factor=(2.0, 1.5)),
                   until=lambda s: list(s.motor_current_factor) == [2.0, 1.5])
    assert goal() == [boosted, round(0.45 / 2.69e-3)]
    assert list(drv.last_status.current_factor_clamped) == [False, False]
    assert run_for(drv, lc, 1.0, command(current_factor=(5.0, 0.0)),
                   until=lambda s: list(s.current_factor_clamped) == [True, True])
    assert goal() == [boosted, nominal] and list(drv.last_status.motor_current_factor) == [2, 1]
    assert run_for(drv, lc, 1.0, command(current_factor=(2.0, 2.0)),
                   until=lambda s: list(s.motor_current_factor) == [2.0, 2.0])
    rejected = drv.commands_rejected
    lc.publish(drv.cfg.command_channel, command(current_factor=(float("nan"), 2.0)))
    drv.step()
    assert drv.commands_rejected == rejected + 1
    assert "motor_current_factor" in drv.last_rejection
    assert run_for(drv, lc, 1.5, None, until=lambda s: s.safe_state)
    assert goal() == [nominal] * 2 and list(drv.last_status.motor_current_factor) == [1, 1]


def test_status_rate_is_30hz(rig):
    """A status goes out once per 1/30 s of the driver's clock, however often it is stepped
    (the driver's injectable clock, advanced by the test: no wall-time assertion)."""
    drv, _, _, lc, statuses = rig
    now = [time.monotonic() + 1.0]
    drv.clock = lambda: now[0]
    for steps_per_s, expected in ((100, 30), (30, 30), (10, 10)):
        n0 = len(statuses)
        for _ in range(steps_per_s):  # one second of the driver's clock
            lc.publish(drv.cfg.command_channel, command())
            drv.step()
            now[0] += 1.0 / steps_per_s
        drv.step()  # dispatch the last status to the test's subscriber
        now[0] += 1e-6
        assert abs(len(statuses) - n0 - expected) <= 1, (steps_per_s, len(statuses) - n0)


def test_command_timeout_enters_safe_state_and_recovers(rig):
    drv, servos, board, lc, statuses = rig
    assert run_for(drv, lc, 2.0, command((0.5, 0.5), [0] * 6),
                   until=lambda s: not s.safe_state and not any(s.brake_state))
    t_last = time.monotonic()
    assert run_for(drv, lc, 1.5, None, until=lambda s: s.safe_state)
    assert time.monotonic() - t_last >= 0.45
    assert run_for(drv, lc, 0.5, None, until=lambda s: list(s.brake_state) == [bool(b) for b in SAFE])
    held = [servos.servos[i].get("goal_position") for i in (1, 2)]
    present = [servos.servos[i].get("present_position") for i in (1, 2)]
    assert np.allclose(held, present, atol=40)  # holding where the motors were
    assert run_for(drv, lc, 1.0, command((0.1, 0.1), [0] * 6), until=lambda s: not s.safe_state)


def test_corrupted_and_truncated_frames_dropped_and_counted(rig):
    drv, _, board, lc, statuses = rig
    run_for(drv, lc, 0.3, command())
    before = drv.last_status.board_frames_dropped
    board.corrupt_reports(3)
    board.truncate_reports(2)
    board.drop_reports(2)
    assert run_for(drv, lc, 2.0, command(), until=lambda s: s.board_frames_dropped >= before + 5
                   and s.board_reports_missed >= 7)
    assert run_for(drv, lc, 1.0, command(), until=lambda s: s.board_fresh)  # good frames resume


def test_board_port_loss_stale_then_recovery(rig):
    drv, _, board, lc, statuses = rig
    run_for(drv, lc, 0.3, command())
    assert drv.last_status.board_fresh
    board.close_port()
    n0 = len(statuses)
    assert run_for(drv, lc, 1.0, command(), until=lambda s: not s.board_fresh)
    run_for(drv, lc, 0.3, command())
    assert len(statuses) - n0 >= 8  # status keeps publishing while the board is gone
    assert "board stale" in drv.last_status.fault_text
    board.reopen_port()
    assert run_for(drv, lc, 2.0, command(), until=lambda s: s.board_fresh)
    assert drv.last_status.board_reconnects >= 1


def test_servo_hardware_error_and_silence_flagged(rig):
    drv, servos, _, lc, statuses = rig
    servos.set_hardware_error(2, 0x24)  # overheating + overload
    assert run_for(drv, lc, 1.0, command(), until=lambda s: s.motor_hardware_error[1] == 0x24)
    s = drv.last_status
    assert "servo 2 hardware error 0x24" in s.fault_text and "overheating" in s.fault_text
    assert list(s.motor_torque_enabled) == [True, False]
    servos.set_silent(1)
    assert run_for(drv, lc, 1.0, command(), until=lambda s: not s.servo_fresh[0])
    assert "servo 1 not responding" in drv.last_status.fault_text
    assert drv.last_status.servo_comm_errors[0] >= 1


def test_keyboard_interrupt_disables_torque(rig, monkeypatch):
    drv, servos, _, lc, _ = rig
    assert servos.servos[1].get("torque_enable") == 1
    calls = []
    real_step = drv.step

    def step():
        calls.append(1)
        if len(calls) > 3:
            raise KeyboardInterrupt
        return real_step()

    monkeypatch.setattr(drv, "step", step)
    drv.run()
    assert servos.servos[1].get("torque_enable") == 0 and servos.servos[2].get("torque_enable") == 0


def test_dynamixel_port_loss_reopened_servos_fresh_again(rig):
    drv, servos, _, lc, statuses = rig
    assert run_for(drv, lc, 1.0, command(), until=lambda s: all(s.servo_fresh))
    servos.close_port()
    assert run_for(drv, lc, 2.0, command(), until=lambda s: not any(s.servo_fresh))
    assert "not responding" in drv.last_status.fault_text
    for i in (1, 2):  # the servos lost power meanwhile: torque off
        servos.servos[i].set("torque_enable", 0)
    servos.reopen_port()
    assert run_for(drv, lc, 3.0, command(), until=lambda s: all(s.servo_fresh)
                   and s.servo_reconnects >= 1)
    assert [servos.servos[i].get("torque_enable") for i in (1, 2)] == [1, 1]  # configured again
