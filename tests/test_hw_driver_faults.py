"""The driver under bad messages and a stopped command stream, with fake devices and an injected
clock (no sleeps, no timing assertions): any bytes on the command channel are decoded or refused
(counted, reason in hand_status_t), never raised; the safe state comes within command_timeout
plus one status period of the last valid command."""

import math

import lcm
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from drake_hand.hardware.config import HardwareConfig, ServoConfig
from drake_hand.hardware.driver import HandDriver
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t
from drake_hand.hardware.servo_bus import ServoState


class FakeClock:
    def __init__(self, t=100.0):
        self.t = t

    def __call__(self):
        return self.t


class FakeServos:
    """ServoBus stand-in: both servos answer at fixed positions."""

    def __init__(self):
        self.ids = [1, 2]
        self.comm_errors = np.zeros(2, int)
        self.replies_dropped = np.zeros(2, int)
        self.port = object()
        self.goals = []
        self.fresh = np.ones(2, bool)

    def read_state(self):
        return ServoState(np.array([0.5, 0.7]), np.zeros(2), np.zeros(2), np.zeros(2, int),
                          self.fresh.copy())

    def write_goal_positions(self, q):
        self.goals.append(np.asarray(q, float).copy())
        return True

    def write_goal_currents(self, units):
        self.goal_currents = list(units)
        return True

    def take_reconnected(self):
        return False

    def set_torque(self, enabled, raise_on_error=True):
        return [True, True]

    def close(self):
        pass


class FakeDecoder:
    frames_dropped = 0


class FakeBoard:
    latest = None
    fresh = True
    last_error_text = ""
    reports_missed = 0
    reconnects = 0
    decoder = FakeDecoder()

    def __init__(self):
        self.brakes = []

    def poll(self):
        return []

    def send_brakes(self, b):
        self.brakes.append(list(b))

    def age(self):
        return 0.01

    def close(self):
        pass


SAFE = [1, 0, 1, 0, 1, 0]


def make_driver(clock=None):
    cfg = HardwareConfig(dynamixel_port="fake", board_port="fake", safe_brakes=SAFE)
    clock = clock or FakeClock()
    drv = HandDriver(cfg, lcm.LCM("memq://"), servo=ServoConfig(), servo_bus=FakeServos(),
                     board_link=FakeBoard(), clock=clock, wall_clock=lambda: 1.7e9)
    return drv, clock


def command(motor=(1.0, 2.0), brakes=(0,) * 6, utime=42):
    c = hand_command_t()
    c.utime = utime
    c.motor_position = [float(x) for x in motor]
    c.brake = [bool(b) for b in brakes]
    c.motor_current_factor = [1.0, 1.0]
    return c.encode()


def test_truncated_command_is_refused_and_reported():
    drv, _ = make_driver()
    drv._on_command("HAND_COMMAND", command()[:-3])  # right fingerprint, cut short
    s = drv.status_message()
    assert (drv.commands_rejected, s.commands_rejected, s.commands_received) == (1, 1, 0)
    assert "truncated" in s.last_rejection or "decode" in s.last_rejection, s.last_rejection


def test_refusals_name_their_reason():
    drv, _ = make_driver()
    drv._on_command("HAND_COMMAND", b"\x00" * 8 + command()[8:])  # wrong fingerprint
    assert "fingerprint" in drv.status_message().last_rejection
    drv._on_command("HAND_COMMAND", command(motor=(math.nan, 1.0)))
    s = drv.status_message()
    assert s.commands_rejected == 2 and "motor_position" in s.last_rejection
    drv._on_command("HAND_COMMAND", command())
    s = drv.status_message()
    assert s.commands_received == 1 and s.commands_rejected == 2  # the reason stays


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=120))
def test_any_bytes_are_handled_without_raising(data):
    drv, _ = make_driver()
    drv._on_command("HAND_COMMAND", data)
    assert drv.commands_received + drv.commands_rejected == 1
    hand_status_t.decode(drv.status_message().encode())  # the status still encodes


@settings(max_examples=100, deadline=None)
@given(st.binary(min_size=1, max_size=60), st.integers(0, 80))
def test_mutated_commands_never_stop_step(tail, cut):
    drv, clock = make_driver()
    good = command()
    drv.lc.publish(drv.cfg.command_channel, good[:cut] + tail)
    drv._subscription = drv.lc.subscribe(drv.cfg.command_channel, drv._on_command)
    drv.lc.publish(drv.cfg.command_channel, good[:cut] + tail)
    clock.t += 0.04
    drv.step()  # must not raise
    assert drv.commands_received + drv.commands_rejected >= 1


# --- the safe state on time (item 3): injected clock, no sleeps --------------------------------
def wait_until(cond, seconds=5.0):
    """Bounded wait for another thread (not a timing assertion)."""
    import time

    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        if cond():
            return True
        time.sleep(0.002)
    return cond()


def test_commands_are_stamped_when_they_arrive_not_when_step_runs():
    drv, clock = make_driver()
    drv._subscription = drv.lc.subscribe(drv.cfg.command_channel, drv._on_command)
    assert drv.start_receiver()
    try:
        drv.lc.publish(drv.cfg.command_channel, command())
        assert wait_until(lambda: drv.commands_received == 1)  # handled without a step
        t_arrival = clock.t
        clock.t += 0.3  # the driver was busy: its next step starts 0.3 s later
        drv.step()
        assert not drv.safe_state
        clock.t = t_arrival + drv.cfg.command_timeout + 1e-3
        drv.step()
        assert drv.safe_state  # 0.5 s after arrival, not 0.5 s after the step that saw it
        assert drv.board.brakes[-1] == SAFE
    finally:
        drv.stop()
        drv.shutdown()


def test_safe_state_within_timeout_plus_one_period_for_any_step_phase():
    period = 1.0 / 30.0
    for phase in np.linspace(0.0, period, 7, endpoint=False):
        drv, clock = make_driver()
        clock.t = 100.0 + phase
        drv._on_command("HAND_COMMAND", command())
        t_last = clock.t
        next_periodic = 100.0
        entered = None
        while clock.t < t_last + 2.0:
            drv.step()
            if drv.safe_state:
                entered = clock.t
                break
            next_periodic += period
            while next_periodic <= clock.t:
                next_periodic += period
            clock.t = drv.next_step_time(next_periodic)  # what run() sleeps until
        assert entered is not None
        assert entered - t_last <= drv.cfg.command_timeout + period, (phase, entered - t_last)
        assert drv.board.brakes[-1] == SAFE


def test_command_expiring_during_the_servo_reads_is_acted_on_in_that_step():
    drv, clock = make_driver()
    drv._on_command("HAND_COMMAND", command())
    t_last = clock.t
    real_read = drv.servos.read_state

    def slow_read():  # the reads take 80 ms and the command expires meanwhile
        clock.t += 0.08
        return real_read()

    drv.servos.read_state = slow_read
    clock.t = t_last + drv.cfg.command_timeout - 0.04
    drv.step()
    assert drv.safe_state and drv.board.brakes[-1] == SAFE
