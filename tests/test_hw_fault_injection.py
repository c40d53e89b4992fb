"""`drake-hand emulate --fault`: the syntax, one-line refusals, and faults that the driver sees
(real dynamixel-sdk and pyserial over ptys, LCM memq:// only)."""

import time

import lcm
import pytest
from typer.testing import CliRunner

from drake_hand.emulation.emulated_hand import EmulatedHand
from drake_hand.emulation.faults import Fault, FaultError, FaultSchedule, parse_fault
from drake_hand.hardware.config import HardwareConfig
from drake_hand.hardware.driver import HandDriver


@pytest.mark.parametrize("text,fault", [
    ("servo2:late=60ms", Fault(2, "late", 0.06)),
    ("servo1:hwerror=0x20@3s", Fault(1, "hwerror", 0x20, 3.0)),
    ("servo2:short", Fault(2, "short")),
    ("servo1:badcrc", Fault(1, "badcrc")),
    ("servo2:bitflip@500ms", Fault(2, "bitflip", None, 0.5)),
    ("servo2:silent", Fault(2, "silent")),
    ("board:corrupt=0.25", Fault("board", "corrupt", 0.25)),
    ("board:silent=1s", Fault("board", "silent", 1.0)),
    ("board:portloss=2s@5s", Fault("board", "portloss", 2.0, 5.0)),
])
def test_fault_syntax(text, fault):
    assert parse_fault(text) == fault


@pytest.mark.parametrize("text,words", [
    ("servo2", "TARGET:KIND"), ("motor1:late=1ms", "unknown target"),
    ("servo2:slow", "unknown servo fault"), ("servo2:late", "needs a delay"),
    ("servo2:late=fast", "late=fast"), ("servo2:hwerror=0x100", "1..0xFF"),
    ("board:corrupt=2", "(0, 1]"), ("servo1:short=3", "takes no value"),
    ("board:portloss@soon", "soon"), ("board:late=1s", "unknown board fault"),
])
def test_bad_fault_refused(text, words):
    with pytest.raises(FaultError) as e:
        parse_fault(text)
    assert text in str(e.value) and words in str(e.value) and "\n" not in str(e.value)


def test_cli_refuses_bad_fault_in_one_line():
    from drake_hand.cli import app

    r = CliRunner().invoke(app, ["emulate", "--physics", "internal", "--duration", "0.2",
                                 "--fault", "servo2:late=abc"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert [ln for ln in r.output.splitlines() if ln.startswith("error")] == [
        ln for ln in r.output.splitlines() if "servo2:late=abc" in ln]
    r = CliRunner().invoke(app, ["emulate", "--physics", "internal", "--duration", "0.2",
                                 "--fault", "servo7:silent"])
    assert r.exit_code == 2 and "no servo 7" in r.output


def test_cli_injects_faults():
    from drake_hand.cli import app

    r = CliRunner().invoke(app, ["emulate", "--physics", "internal", "--duration", "0.6",
                                 "--fault", "servo2:late=60ms", "--fault", "board:corrupt=0.5"])
    assert r.exit_code == 0, r.output
    assert "fault injected: servo 2 late 0.06" in r.output
    assert "fault injected: board corrupt 0.5" in r.output


def run_driver(drv, seconds, until):
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        s = drv.step()
        if s is not None and until(s):
            return s
        time.sleep(0.01)
    return None


def test_driver_sees_injected_faults(tmp_path):
    with EmulatedHand(tmp_path) as hand:
        cfg = HardwareConfig(dynamixel_port=hand.dynamixel_port, board_port=hand.board_port,
                             servo_timeout_ms=20.0, board_reconnect_min=0.05,
                             board_reconnect_max=0.1)
        drv = HandDriver(cfg, lcm.LCM("memq://"))
        drv.start()
        try:
            assert run_driver(drv, 2.0, lambda s: all(s.servo_fresh) and s.board_fresh)
            sched = FaultSchedule(hand, [parse_fault("servo2:late=60ms"),
                                         parse_fault("board:portloss=0.3s")],
                                  echo=lambda s: None).start()
            s = run_driver(drv, 3.0, lambda s: not s.servo_fresh[1] and not s.board_fresh)
            assert s is not None and s.servo_fresh[0]
            assert s.servo_replies_dropped[1] + s.servo_bytes_flushed > 0
            assert "servo 2 not responding" in s.fault_text
            assert run_driver(drv, 3.0, lambda s: s.board_fresh and s.board_reconnects >= 1)
            assert len(sched.applied) == 2
        finally:
            drv.shutdown()
