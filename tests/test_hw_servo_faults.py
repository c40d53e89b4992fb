"""Servo replies under faults (issue 13): late, short, bad-CRC, foreign, bit-flipped replies and
silence, through the real dynamixel-sdk and pyserial over a pty. A reply becomes a value only if
its ID, instruction, length and CRC are right; otherwise it is dropped and counted, and the
servo keeps its last good values, marked not fresh."""

import time

import pytest

from drake_hand.emulation import servo_emulator as se
from drake_hand.hardware.servo_bus import ServoBus

TRUE_POS = (1.0, 2.0)  # rad


@pytest.fixture
def emu():
    with se.ServoEmulator(ids=(1, 2)) as e:
        for i, q in zip((1, 2), TRUE_POS):
            e.set_position(i, q)  # torque stays off: the servos stay there
        yield e


@pytest.fixture
def bus(emu):
    b = ServoBus(emu.path, ids=(1, 2), timeout_ms=20.0)
    b.open()
    yield b
    b.close()


def read_for(bus, seconds, until=None):
    """read_state() for up to `seconds`; every state read, and whether `until` held."""
    states, t_end = [], time.monotonic() + seconds
    while time.monotonic() < t_end:
        states.append(bus.read_state())
        if until is not None and until(states[-1]):
            return states, True
    return states, False


def assert_only_true_values(states):
    """Every value marked fresh is the one the servo holds (no made-up readings)."""
    for st in states:
        for i in range(2):
            if st.ok[i]:
                assert st.position[i] == pytest.approx(TRUE_POS[i], abs=2e-3), st
                assert abs(st.current[i]) < 1e-9 and abs(st.velocity[i]) < 1e-9, st


@pytest.mark.parametrize("kind,value", [("late", 0.03), ("late", 0.05), ("short", 1),
                                        ("badcrc", 1), ("bitflip", 1), ("foreign", 1),
                                        ("silent", 1)])
def test_faulty_replies_never_become_values(emu, bus, kind, value):
    good, _ = read_for(bus, 0.5, until=lambda st: st.ok.all())
    assert good[-1].ok.all()
    dropped0 = bus.replies_dropped.copy()
    if kind == "silent":
        emu.set_silent(2)
    else:
        emu.set_fault(2, kind, value)
    t0 = time.monotonic()
    states, stale = read_for(bus, 2.0, until=lambda st: not st.ok[1]
                             and time.monotonic() - t0 > 0.6)
    assert stale, f"servo 2 never flagged not fresh under {kind}"
    assert_only_true_values(states)
    # flagged within 0.5 s of the fault starting, and never fresh again while it lasts. Not for
    # bit flips (some flips leave a valid packet) nor late replies: on a loaded machine the bus
    # can be descheduled long enough for a late reply to arrive inside its own window, where it
    # is the true answer (assert_only_true_values holds either way).
    first_stale = next(k for k, st in enumerate(states) if not st.ok[1])
    assert all(not st.ok[1] for st in states[first_stale + 3:]) or kind in ("bitflip", "late")
    assert bus.replies_dropped[1] > dropped0[1] or bus.comm_errors[1] > 0
    assert states[-1].position[1] == pytest.approx(TRUE_POS[1], abs=2e-3)  # last good kept
    # servo 1 keeps being read (the fault of servo 2 does not blind the bus, which would leave it
    # fresh in almost no read). Idle or beside two busy processes it is fresh in 99-100 % of the
    # reads; a quarter leaves room for the bus being descheduled under a late reply.
    assert sum(st.ok[0] for st in states) >= len(states) // 4
    emu.clear_faults()
    _, back = read_for(bus, 3.0, until=lambda st: st.ok.all())
    assert back


def test_late_reply_in_the_next_window_is_dropped(emu, bus):
    """A reply later than the timeout lands inside a later request's window: dropped, counted,
    never taken for the answer (seen before the fix: 0.000 rad and 57 A, marked fresh)."""
    # The reply timeout is 20 ms plus the packet's transfer time (about 4 ms at 57600 baud):
    # 40 ms late lands well inside the next request's window.
    emu.set_fault(2, "late", 0.04)
    states, _ = read_for(bus, 1.5)
    assert_only_true_values(states)
    assert bus.replies_dropped[1] + bus.bytes_flushed > 0


def test_hardware_error_bits_reported_values_still_true(emu, bus):
    emu.set_hardware_error(2, 0x24)  # overheating + electrical shock
    states, ok = read_for(bus, 1.0, until=lambda st: st.hardware_error[1] == 0x24)
    assert ok
    assert_only_true_values(states)
    assert "overheating" in bus.last_error_text[1]


def test_vanished_port_reopened_with_backoff_and_servos_fresh_again(tmp_path):
    with se.ServoEmulator(ids=(1, 2), link_path=tmp_path / "dxl") as emu:
        bus = ServoBus(emu.path, ids=(1, 2), timeout_ms=20.0, reconnect_min=0.02,
                       reconnect_max=0.1)
        bus.open()
        try:
            _, ok = read_for(bus, 1.0, until=lambda st: st.ok.all())
            assert ok
            emu.close_port()
            _, lost = read_for(bus, 2.0, until=lambda st: not st.ok.any() and not bus.is_open)
            assert lost and "lost" in bus.port_error_text
            emu.reopen_port()
            _, back = read_for(bus, 3.0, until=lambda st: st.ok.all())
            assert back and bus.reconnects == 1 and bus.take_reconnected()
            assert not bus.take_reconnected()
        finally:
            bus.close()
