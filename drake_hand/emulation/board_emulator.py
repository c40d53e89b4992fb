"""Emulated encoder / ToF / brake board behind a pseudo-terminal, speaking board_protocol.

A background thread sends a STATE_REPORT every ``period`` s (30 Hz by default), answers PING with
PONG and applies BRAKE_COMMAND (reflected in the next report's brake mask). The reported values
come from ``set_state(...)`` or from a physics hook ``set_physics(callback)``:
``callback(t: float, brakes: tuple[int, ...]) -> BoardSample`` is called before each report with
the emulator's monotonic time (s) and the 6 current brake states (1 = engaged), so the lead can
read joint angles and ToF ranges from the simulated station and lock/unlock its joints.

Fault injection: ``corrupt_reports(n)``, ``truncate_reports(n)``, ``drop_reports(n)``,
``set_corrupt_fraction(p)`` (that fraction of all reports from now on), ``set_silent(bool)`` (no
reports, no replies), ``close_port()`` / ``reopen_port()``.
"""

from __future__ import annotations

import math
import random
import threading
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from drake_hand.emulation.pty_port import PtyEmulator, PtyPort
from drake_hand.hardware import board_protocol as bp



def angles_to_counts(angles_rad: Sequence[float], zero_offsets: Sequence[int] = (0,) * 6,
                     directions: Sequence[int] = (1,) * 6) -> tuple[int, ...]:
    """Joint angles (rad) -> 12-bit encoder counts: counts = zero + dir * angle * 4096 / 2pi (mod
    4096). The inverse of the driver's conversion with the same offsets and directions."""
    a = np.asarray(angles_rad, float)
    c = np.asarray(zero_offsets) + np.asarray(directions) * np.round(
        a * bp.ENCODER_COUNTS_PER_REV / (2 * math.pi))
    return tuple(int(x) for x in np.mod(c, bp.ENCODER_COUNTS_PER_REV))


@dataclass(frozen=True)
class BoardSample:
    """One sample of the board's sensors: raw encoder counts (6, 0..4095), ToF ranges (8, mm,
    0..255, 255 = no target), ToF status codes (8), fault mask (see board_protocol.StateReport)."""

    encoder_counts: tuple[int, ...] = (0,) * bp.NUM_ENCODERS
    tof_range_mm: tuple[int, ...] = (255,) * bp.NUM_TOF
    tof_status: tuple[int, ...] = (0,) * bp.NUM_TOF
    fault_mask: int = 0


BoardPhysicsCallback = Callable[[float, tuple], BoardSample]


@dataclass
class _Faults:
    corrupt: int = 0
    truncate: int = 0
    drop: int = 0


class BoardEmulator(PtyEmulator):
    """The emulated board: ``BoardEmulator().start()``, open ``path`` with pyserial, ``stop()``."""

    thread_name = "board-emulator"

    def __init__(self, link_path: str | None = None, period: float = 1.0 / 30.0,
                 firmware_id: int = 0xE0E0_0001, seed: int = 0):
        self.port = PtyPort(link_path)
        self.period = period
        self.firmware_id = firmware_id
        self._lock = threading.RLock()
        self._sample = BoardSample()
        self._physics: BoardPhysicsCallback | None = None
        self._brake_mask = 0x3F  # all engaged at power-up
        self._seq = 0
        self._faults = _Faults()
        self._corrupt_fraction = 0.0
        self._silent = False
        self._rng = random.Random(seed)
        self.decoder = bp.FrameDecoder()
        self.reports_sent = 0
        self.brake_commands: list[int] = []  # received masks (last 100)
        self.pings = 0
        self._init_life_cycle()

    @property
    def path(self) -> str:
        return self.port.path

    @property
    def brakes(self) -> tuple[int, ...]:
        """Current brake states (6 values 0/1)."""
        return bp.mask_to_bits(self._brake_mask, bp.NUM_BRAKES)

    # --- life cycle -----------------------------------------------------------------------
    # --- sources ------------------------------------------------------------------------------
    def set_state(self, encoder_counts: Sequence[int] | None = None,
                  tof_range_mm: Sequence[int] | None = None,
                  tof_status: Sequence[int] | None = None, fault_mask: int | None = None) -> None:
        """Set the values reported from now on (None keeps a field)."""
        with self._lock:
            s = self._sample
            self._sample = BoardSample(
                tuple(int(c) & 0xFFFF for c in encoder_counts) if encoder_counts is not None
                else s.encoder_counts,
                tuple(max(0, min(255, int(r))) for r in tof_range_mm) if tof_range_mm is not None
                else s.tof_range_mm,
                tuple(int(c) & 0xFF for c in tof_status) if tof_status is not None
                else s.tof_status,
                fault_mask if fault_mask is not None else s.fault_mask)

    def set_physics(self, callback: BoardPhysicsCallback | None) -> None:
        """Take each report's sample from ``callback(t, brakes) -> BoardSample`` (None = the
        values of set_state). Called from the emulator thread at the report rate."""
        with self._lock:
            self._physics = callback

    # --- fault injection --------------------------------------------------------------------
    def corrupt_reports(self, n: int) -> None:
        """Flip a bit inside each of the next ``n`` reports (they fail CRC or COBS)."""
        with self._lock:
            self._faults.corrupt += n

    def truncate_reports(self, n: int) -> None:
        """Send only the first half (plus the delimiter) of each of the next ``n`` reports."""
        with self._lock:
            self._faults.truncate += n

    def drop_reports(self, n: int) -> None:
        """Skip the next ``n`` reports (their sequence numbers are used up)."""
        with self._lock:
            self._faults.drop += n

    def set_corrupt_fraction(self, p: float) -> None:
        """From now on corrupt each report with probability ``p`` (0 = none)."""
        with self._lock:
            self._corrupt_fraction = float(p)

    def set_silent(self, silent: bool = True) -> None:
        """While silent the board sends nothing (no reports, no PONG) and ignores commands."""
        with self._lock:
            self._silent = bool(silent)

    def close_port(self) -> None:
        """The device vanishes (pty closed, link removed); reports stop."""
        self.port.close()

    def reopen_port(self) -> None:
        """The device comes back (fresh pty behind the same link path)."""
        self.decoder.reset()
        self.port.reopen()

    # --- thread -------------------------------------------------------------------------------
    def _run(self) -> None:
        next_report = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            data = self.port.read(max(0.0, min(0.01, next_report - now)))
            if data is None:
                time.sleep(0.01)
            elif data and not self._silent:
                for msg in self.decoder.feed(data):
                    self._on_message(msg)
            now = time.monotonic()
            if now >= next_report:
                self._send_report(now)
                next_report += self.period
                if next_report < now:  # fell behind (e.g. port closed): do not burst
                    next_report = now + self.period

    def _on_message(self, msg: bp.Message) -> None:
        if isinstance(msg, bp.Ping):
            self.pings += 1
            self.port.write(bp.encode(bp.Pong(msg.nonce, bp.PROTOCOL_VERSION, self.firmware_id)))
        elif isinstance(msg, bp.BrakeCommand):
            with self._lock:
                self._brake_mask = msg.brake_mask & 0x3F
                self.brake_commands = (self.brake_commands + [self._brake_mask])[-100:]

    def _send_report(self, now: float) -> None:
        with self._lock:
            sample = self._physics(now, self.brakes) if self._physics else self._sample
            report = bp.StateReport(self._seq, tuple(sample.encoder_counts),
                                    tuple(sample.tof_range_mm), tuple(sample.tof_status),
                                    self._brake_mask, sample.fault_mask)
            self._seq = (self._seq + 1) & 0xFFFF
            frame = bp.encode(report)
            f = self._faults
            if f.drop > 0 or self._silent:
                f.drop = max(0, f.drop - 1)
                return
            if f.corrupt > 0 or (self._corrupt_fraction > 0
                                 and self._rng.random() < self._corrupt_fraction):
                f.corrupt = max(0, f.corrupt - 1)
                b = bytearray(frame)
                k = self._rng.randrange(0, len(b) - 1)
                b[k] ^= 1 << self._rng.randrange(8)
                if b[k] == 0:  # do not split the frame into two; still corrupt
                    b[k] = 0x01 if frame[k] != 0x01 else 0x02
                frame = bytes(b)
            elif f.truncate > 0:
                f.truncate -= 1
                frame = frame[:len(frame) // 2] + bp.DELIMITER
        if self.port.write(frame):
            self.reports_sent += 1
