"""Faults for the emulated hardware, as ``drake-hand emulate --fault`` takes them.

Syntax: ``TARGET:KIND[=VALUE][@START]``; TARGET is ``servoN`` (the Dynamixel ID N) or ``board``;
START (e.g. ``5s``, ``500ms``; default 0) is when the fault begins, counted from the start of
the emulation. Servo kinds: ``late=DURATION`` (every reply that late), ``short`` (one data byte
missing, length and CRC consistent), ``badcrc``, ``bitflip`` (one random bit per reply),
``foreign`` (replies carry another ID), ``silent`` (no replies), ``hwerror=BITS`` (Hardware Error
Status bits, e.g. ``0x20`` overload; the servo shuts down until rebooted). Board kinds:
``corrupt[=FRACTION]`` (that fraction of the reports corrupted, default all), ``silent[=DURATION]``
(no reports for that long, default for good), ``portloss[=DURATION]`` (the device vanishes and
comes back after that long, default for good). Examples: ``servo2:late=60ms``,
``servo1:hwerror=0x20@3s``, ``board:portloss=2s@5s``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from drake_hand.emulation.servo_emulator import REPLY_FAULTS, parse_duration

SERVO_KINDS = REPLY_FAULTS + ("silent", "hwerror")
BOARD_KINDS = ("corrupt", "silent", "portloss")


class FaultError(ValueError):
    """A --fault text that does not parse; the message names it and says why."""


@dataclass(frozen=True)
class Fault:
    """One fault: ``target`` "board" or a servo ID (int), ``kind``, ``value`` (s for durations,
    bits for hwerror, fraction for corrupt; None = the kind's default), ``start`` (s)."""

    target: object
    kind: str
    value: float | None = None
    start: float = 0.0


def parse_fault(text: str) -> Fault:
    """``servo2:late=60ms@1s`` -> Fault(2, "late", 0.06, 1.0); FaultError naming the text."""
    def bad(why):
        raise FaultError(f"--fault {text!r}: {why}")

    spec = text.strip()
    start = 0.0
    if "@" in spec:
        spec, at = spec.rsplit("@", 1)
        try:
            start = parse_duration(at)
        except ValueError:
            bad(f"start {at!r} is not a duration (e.g. 5s, 500ms)")
    if ":" not in spec:
        bad("expected TARGET:KIND[=VALUE][@START], e.g. servo2:late=60ms or board:portloss=2s")
    target_text, kind_text = spec.split(":", 1)
    kind, _, value_text = kind_text.partition("=")
    target_text, kind = target_text.strip().lower(), kind.strip().lower()
    if target_text == "board":
        target, kinds = "board", BOARD_KINDS
    elif target_text.startswith("servo") and target_text[5:].isdigit():
        target, kinds = int(target_text[5:]), SERVO_KINDS
    else:
        bad(f"unknown target {target_text!r}: expected servoN (Dynamixel ID N) or board")
    if kind not in kinds:
        bad(f"unknown {'board' if target == 'board' else 'servo'} fault {kind!r}: expected "
            f"one of {', '.join(kinds)}")
    value = None
    try:
        if kind == "hwerror":
            if not value_text:
                bad("hwerror needs the bits, e.g. hwerror=0x20 (overload)")
            value = int(value_text, 0)
            if not 0 < value <= 0xFF:
                bad(f"hwerror bits {value_text!r} must be in 1..0xFF")
        elif kind == "late":
            if not value_text:
                bad("late needs a delay, e.g. late=60ms")
            value = parse_duration(value_text)
            if value <= 0:
                bad("the delay must be > 0")
        elif kind == "corrupt" and value_text:
            value = float(value_text)
            if not 0 < value <= 1:
                bad(f"corrupt fraction {value_text!r} must be in (0, 1]")
        elif kind in ("silent", "portloss") and value_text and target == "board":
            value = parse_duration(value_text)
        elif value_text:
            bad(f"{kind} takes no value")
    except ValueError as e:
        if isinstance(e, FaultError):
            raise
        bad(f"bad value {value_text!r} ({e})")
    return Fault(target, kind, value, start)


def apply_fault(hand, fault: Fault) -> None:
    """Start ``fault`` now on an `EmulatedHand` (its end, if it has a duration, is scheduled)."""
    if fault.target == "board":
        board = hand.board
        if fault.kind == "corrupt":
            board.set_corrupt_fraction(1.0 if fault.value is None else fault.value)
        elif fault.kind == "silent":
            board.set_silent(True)
            if fault.value is not None:
                threading.Timer(fault.value, board.set_silent, (False,)).start()
        elif fault.kind == "portloss":
            board.close_port()
            if fault.value is not None:
                threading.Timer(fault.value, board.reopen_port).start()
        return
    servos = hand.servos
    if fault.target not in servos.servos:
        raise FaultError(f"--fault servo{fault.target}: no servo {fault.target} on the bus "
                         f"(IDs {sorted(servos.servos)})")
    if fault.kind == "silent":
        servos.set_silent(fault.target)
    elif fault.kind == "hwerror":
        servos.set_hardware_error(fault.target, int(fault.value))
    else:
        servos.set_fault(fault.target, fault.kind, 1.0 if fault.value is None else fault.value)


class FaultSchedule:
    """Applies faults at their start times (s after ``start()``) from a daemon thread."""

    def __init__(self, hand, faults: list[Fault], echo=print):
        self.hand = hand
        self.faults = sorted(faults, key=lambda f: f.start)
        self.echo = echo
        self.applied: list[Fault] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> "FaultSchedule":
        self._thread = threading.Thread(target=self._run, name="fault-schedule", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        t0 = time.monotonic()
        for f in self.faults:
            if self._stop.wait(max(0.0, t0 + f.start - time.monotonic())):
                return
            apply_fault(self.hand, f)
            self.applied.append(f)
            self.echo(f"fault injected: {describe(f)}")


def describe(f: Fault) -> str:
    target = "board" if f.target == "board" else f"servo {f.target}"
    value = "" if f.value is None else (f" 0x{int(f.value):02X}" if f.kind == "hwerror"
                                        else f" {f.value:g}")
    return f"{target} {f.kind}{value}" + (f" (from {f.start:g} s)" if f.start else "")
