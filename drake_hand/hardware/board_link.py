"""pyserial link to the encoder/ToF/brake board (docs/board_protocol.md).

Non-blocking: ``poll()`` reads whatever arrived, decodes it and tracks the newest STATE_REPORT and
its age. If the port disappears (open fails or a read/write raises), the link closes it and
retries with exponential back-off (``reconnect_min`` doubling up to ``reconnect_max`` s) on later
``poll()`` calls. Times are from ``clock`` (s, monotonic).
"""

from __future__ import annotations

import time
from typing import Callable

import serial

from drake_hand.hardware import board_protocol as bp


class BoardLink:
    """The PC end of the board link."""

    def __init__(self, port: str, baud: int = 115200, stale_timeout: float = 0.2,
                 reconnect_min: float = 0.1, reconnect_max: float = 2.0,
                 clock: Callable[[], float] = time.monotonic):
        self.port_name = port
        self.baud = baud
        self.stale_timeout = stale_timeout
        self.reconnect_min = reconnect_min
        self.reconnect_max = reconnect_max
        self.clock = clock
        self.decoder = bp.FrameDecoder()
        self.ser: serial.Serial | None = None
        self.latest: bp.StateReport | None = None
        self.latest_time: float | None = None  # clock() when ``latest`` arrived
        self.last_pong: bp.Pong | None = None
        self.errors: list[bp.Error] = []  # ERROR messages from the board (last 20)
        self.reports = 0
        self.reports_missed = 0  # gaps in the sequence numbers
        self.reconnects = 0  # successful re-opens after a loss
        self.last_error_text = ""
        self._backoff = reconnect_min
        self._next_attempt = 0.0
        self._ever_open = False

    # --- connection ----------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self.ser is not None

    def open(self) -> bool:
        """Try to open the port now; False (and a back-off scheduled) if it fails."""
        self._close_port()
        try:
            self.ser = serial.Serial(self.port_name, self.baud, timeout=0, write_timeout=0.1)
        except (serial.SerialException, OSError, ValueError) as e:
            self.last_error_text = f"board port {self.port_name}: {e}"
            self._schedule_retry()
            return False
        self.decoder.reset()
        if self._ever_open:
            self.reconnects += 1
        self._ever_open = True
        self._backoff = self.reconnect_min
        self.last_error_text = ""
        return True

    def close(self) -> None:
        self._close_port()

    def _close_port(self) -> None:
        if self.ser is not None:
            try:
                self.ser.close()
            except Exception:
                pass
            self.ser = None

    def _schedule_retry(self) -> None:
        self._next_attempt = self.clock() + self._backoff
        self._backoff = min(self._backoff * 2.0, self.reconnect_max)

    def _lost(self, e: Exception) -> None:
        self.last_error_text = f"board port {self.port_name} lost: {e}"
        self._close_port()
        self._backoff = self.reconnect_min
        self._schedule_retry()

    # --- I/O -------------------------------------------------------------------------------------
    def poll(self) -> list[bp.Message]:
        """Read and decode what arrived (reconnecting if due); returns the new messages."""
        if self.ser is None:
            if self.clock() < self._next_attempt or not self.open():
                return []
        try:
            data = self.ser.read(4096)
        except (serial.SerialException, OSError, TypeError) as e:
            self._lost(e)
            return []
        msgs = self.decoder.feed(data) if data else []
        for m in msgs:
            self._on_message(m)
        return msgs

    def _on_message(self, m: bp.Message) -> None:
        if isinstance(m, bp.StateReport):
            if self.latest is not None:
                gap = (m.seq - self.latest.seq - 1) & 0xFFFF
                if gap < 1000:  # a larger jump is a board reset, not loss
                    self.reports_missed += gap
            self.latest = m
            self.latest_time = self.clock()
            self.reports += 1
        elif isinstance(m, bp.Pong):
            self.last_pong = m
        elif isinstance(m, bp.Error):
            self.errors = (self.errors + [m])[-20:]

    def send(self, msg: bp.Message) -> bool:
        """Send one message; False if the port is closed or the write failed."""
        if self.ser is None:
            return False
        try:
            self.ser.write(bp.encode(msg))
            return True
        except (serial.SerialException, OSError) as e:
            self._lost(e)
            return False

    def send_brakes(self, brakes) -> bool:
        """Send BRAKE_COMMAND for 6 brake states (1 = engaged)."""
        return self.send(bp.BrakeCommand(bp.bits_to_mask(brakes)))

    def ping(self, timeout: float = 0.5, nonce: int = 0x5A5A) -> bp.Pong | None:
        """Blocking: send PING and wait up to ``timeout`` s for the matching PONG."""
        if self.ser is None and not self.open():
            return None
        self.last_pong = None
        if not self.send(bp.Ping(nonce)):
            return None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.poll()
            if self.last_pong is not None and self.last_pong.nonce == nonce:
                return self.last_pong
            time.sleep(0.005)
        return None

    # --- freshness -------------------------------------------------------------------------------
    def age(self) -> float:
        """Seconds since the newest STATE_REPORT arrived (inf if none yet)."""
        return float("inf") if self.latest_time is None else self.clock() - self.latest_time

    @property
    def fresh(self) -> bool:
        """A STATE_REPORT arrived within ``stale_timeout`` s."""
        return self.age() <= self.stale_timeout
