"""A thin layer over dynamixel_sdk for the hand's two XM430-W350-R servos (Protocol 2.0).

Motor angle convention (docs/architecture.md): rad of the motor shaft, winding = positive.
``motor_rad = direction * (counts * 2 pi / 4096 - zero_offset)``; positions are multi-turn
(current-based position mode 5 allows +-256 rev). Currents in A (2.69 mA per unit), velocities
in rad/s (0.229 rpm per unit). Arrays are ordered like ``ids`` (left, right).

Every method catches port exceptions (a vanished device) and reports them as comm failures;
nothing here raises during normal operation except ``open()`` / ``check()``.

Replies (cyclic reads): the SDK sends the sync read and finds each status packet (header, CRC);
this module then checks every packet before its bytes become a value: the ID is one that was
asked and has not answered yet, the instruction is 0x55, the length is exactly the one asked, and
the error byte has no error bits (bit 7, Alert, triggers a read of Hardware Error Status). Any
other packet is dropped and counted (``replies_dropped`` per servo, ``foreign_replies``), the
servo is not fresh this cycle and keeps its last good values. Bytes waiting before a request
(a late reply) are flushed and counted (``bytes_flushed``). A reply that arrives after its read
timed out can still land in a later request's window: the state read rotates through
``STATE_READS`` (four shapes of different lengths, all ending at Present Position) and never
reuses, for a servo, a shape whose reply is still outstanding (asked, not accepted) within
``late_horizon`` s, so a late reply always has the wrong length and is dropped.

A vanished port (an exception from pyserial) is closed and reopened with exponential back-off
(``reconnect_min`` doubling to ``reconnect_max`` s, as the board link); ``reconnects`` counts
the successful reopenings and ``take_reconnected()`` tells the driver to configure again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from dynamixel_sdk import (
    COMM_RX_CORRUPT,
    COMM_SUCCESS,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from drake_hand.hardware.xm430 import (
    ADDR_CURRENT_LIMIT,
    ADDR_GOAL_CURRENT,
    ADDR_GOAL_POSITION,
    ADDR_HARDWARE_ERROR_STATUS,
    ADDR_OPERATING_MODE,
    ADDR_POSITION_P_GAIN,
    ADDR_PRESENT_CURRENT,
    ADDR_TORQUE_ENABLE,
    AMP_PER_CURRENT_UNIT,
    HARDWARE_ERROR_BITS,
    MODE_CURRENT_BASED_POSITION,
    MODEL_NUMBER,
    PRESENT_STATE_LENGTH,
    RAD_PER_COUNT,
    RAD_S_PER_VELOCITY_UNIT,
)


#: Shapes of the present-state read, (start address, length), rotated (see the module
#: docstring). Each ends at Present Position (132..135): the last 10 bytes are current (2),
#: velocity (4), position (4).
STATE_READS = ((ADDR_PRESENT_CURRENT, PRESENT_STATE_LENGTH), (124, 12), (123, 13), (122, 14))
#: Shapes of the Hardware Error Status read (the status byte is the last).
HARDWARE_ERROR_READS = ((ADDR_HARDWARE_ERROR_STATUS, 1), (69, 2), (68, 3))
#: Status packet: LEN = instruction + error + data + CRC.
_STATUS_OVERHEAD = 4


class ServoBusError(RuntimeError):
    """The bus could not be opened or a servo is missing / of the wrong model."""


def describe_hardware_error(bits: int) -> str:
    """Hardware Error Status bits -> 'overload, overheating' ('' if 0)."""
    return ", ".join(name for b, name in HARDWARE_ERROR_BITS.items() if bits >> b & 1) or (
        f"bits 0x{bits:02X}" if bits else "")


def _signed(value: int, nbytes: int) -> int:
    bits = 8 * nbytes
    value &= (1 << bits) - 1
    return value - (1 << bits) if value >> (bits - 1) else value


class _PortHandler(PortHandler):
    """PortHandler with a configurable reply latency instead of the SDK's fixed 2*16+2 ms."""

    def __init__(self, port_name: str, latency_ms: float):
        super().__init__(port_name)
        self.latency_ms = latency_ms

    def setPacketTimeout(self, packet_length):  # noqa: N802 (SDK name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + self.latency_ms


@dataclass
class ServoState:
    """One read of both servos. ``ok[i]`` False => the values of i are the previous ones."""

    position: np.ndarray = field(default_factory=lambda: np.zeros(2))  # rad
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))  # rad/s
    current: np.ndarray = field(default_factory=lambda: np.zeros(2))  # A
    hardware_error: np.ndarray = field(default_factory=lambda: np.zeros(2, int))  # address 70
    ok: np.ndarray = field(default_factory=lambda: np.zeros(2, bool))


class ServoBus:
    """The two servos on one Protocol 2.0 port.

    ``bus = ServoBus("/dev/ttyUSB0", ids=(1, 2)); bus.open(); bus.check(); bus.configure(...)``;
    then per cycle ``bus.write_goal_positions(q)`` and ``bus.read_state()``.
    """

    def __init__(self, port: str, ids: Sequence[int] = (1, 2), baud_rate: int = 57600,
                 directions: Sequence[int] = (1, 1), zero_offsets: Sequence[float] = (0.0, 0.0),
                 timeout_ms: float = 34.0, reprobe_period: float = 0.5,
                 reconnect_min: float = 0.1, reconnect_max: float = 2.0,
                 late_horizon: float = 1.0, clock=time.monotonic):
        self.port_name = port
        self.ids = [int(i) for i in ids]
        self.baud_rate = baud_rate
        self.directions = np.asarray(directions, float)
        self.zero_offsets = np.asarray(zero_offsets, float)
        self.timeout_ms = timeout_ms
        self.reprobe_period = reprobe_period
        self.ph = PacketHandler(2.0)
        self.port: _PortHandler | None = None
        n = len(self.ids)
        self.comm_errors = np.zeros(n, int)  # cumulative failed transactions per servo
        self.responsive = np.ones(n, bool)
        self.last_error_text = [""] * n  # latest failure per servo ("" = fine)
        self._last_probe = np.zeros(n)
        self._consecutive_failures = np.zeros(n, int)
        self.max_consecutive_failures = 3
        self._state = ServoState(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, int),
                                 np.zeros(n, bool))
        self.clock = clock
        self.reconnect_min = reconnect_min
        self.reconnect_max = reconnect_max
        self.late_horizon = late_horizon
        self.replies_dropped = np.zeros(n, int)  # wrong length / refused / duplicate, per servo
        self.foreign_replies = 0  # valid packets from an ID that was not asked
        self.corrupt_replies = 0  # packets failing the CRC (or cut short), servo unknown
        self.bytes_flushed = 0  # bytes waiting before a request (late replies), discarded
        self.reconnects = 0
        self.last_good_time = np.full(n, -np.inf)  # clock() of each servo's last accepted reply
        self.port_error_text = ""
        self._outstanding: list[dict[tuple, float]] = [{} for _ in range(n)]
        self._shape_counter = 0
        self._backoff = reconnect_min
        self._next_attempt = 0.0
        self._reconnected = False
        self._ever_open = False

    # --- conversions ---------------------------------------------------------------------------
    def counts_to_rad(self, counts) -> np.ndarray:
        """Servo position counts (array like ids) -> motor angles, rad."""
        return self.directions * (np.asarray(counts, float) * RAD_PER_COUNT - self.zero_offsets)

    def rad_to_counts(self, rad) -> np.ndarray:
        """Motor angles, rad -> servo goal position counts (rounded, int)."""
        servo = self.directions * np.asarray(rad, float) + self.zero_offsets
        return np.round(servo / RAD_PER_COUNT).astype(int)

    # --- connection ---------------------------------------------------------------------------
    def open(self) -> None:
        """Open the port; raises ServoBusError naming the device."""
        self.close()
        port = _PortHandler(self.port_name, self.timeout_ms)
        try:
            ok = port.openPort() and port.setBaudRate(self.baud_rate)
        except Exception as e:
            raise ServoBusError(f"cannot open Dynamixel port {self.port_name!r}: {e}") from None
        if not ok:
            raise ServoBusError(f"cannot open Dynamixel port {self.port_name!r} at "
                                f"{self.baud_rate} baud")
        self.port = port
        if self._ever_open:
            self.reconnects += 1
            self._reconnected = True
        self._ever_open = True
        self._backoff = self.reconnect_min
        self.port_error_text = ""
        for o in self._outstanding:
            o.clear()

    @property
    def is_open(self) -> bool:
        return self.port is not None

    def take_reconnected(self) -> bool:
        """True once after each successful reopening (the driver then configures again)."""
        r, self._reconnected = self._reconnected, False
        return r

    def _lost(self, e: Exception) -> None:
        """The port raised: close it and schedule a reopen (back-off)."""
        self.port_error_text = f"Dynamixel port {self.port_name} lost: {e}"
        self.close()
        self._backoff = self.reconnect_min
        self._next_attempt = self.clock() + self._backoff

    def _reopen_if_due(self) -> bool:
        """Try to reopen a lost port when its back-off has passed; True if the port is open."""
        if self.port is not None:
            return True
        if not self._ever_open or self.clock() < self._next_attempt:
            return False
        try:
            self.open()
            return True
        except ServoBusError as e:
            self.port_error_text = str(e)
            self._backoff = min(self._backoff * 2.0, self.reconnect_max)
            self._next_attempt = self.clock() + self._backoff
            return False

    def close(self) -> None:
        if self.port is not None:
            try:
                self.port.closePort()
            except Exception:
                pass
            self.port = None

    def _call(self, fn, *args):
        """Run an SDK call; a port exception counts as a TX failure (result code -1001)."""
        if self.port is None:
            return None
        try:
            return fn(*args)
        except Exception as e:  # serial exceptions / OSError when the device vanished
            self._lost(e)
            return None

    def _fail(self, i: int, text: str) -> None:
        self.comm_errors[i] += 1
        self._consecutive_failures[i] += 1
        if self._consecutive_failures[i] >= self.max_consecutive_failures:
            self.responsive[i] = False  # skip it in the sync read; re-probe periodically
        self.last_error_text[i] = f"servo {self.ids[i]}: {text}"

    def _result_text(self, result) -> str:
        return "port error" if result is None else self.ph.getTxRxResult(result)

    # --- set-up ----------------------------------------------------------------------------------
    def ping(self) -> dict[int, int | None]:
        """{id: model number or None if it did not answer}."""
        found = {}
        for dxl_id in self.ids:
            found[dxl_id] = None
            for _attempt in range(3):  # a lost reply (a loaded host) is worth a retry
                r = self._call(self.ph.ping, self.port, dxl_id)
                if r is not None and r[1] == COMM_SUCCESS:
                    found[dxl_id] = r[0]
                    break
        return found

    def check(self) -> dict[int, int | None]:
        """Ping every servo; raise ServoBusError listing missing or wrong-model servos."""
        found = self.ping()
        problems = [f"servo {i} did not answer" for i, m in found.items() if m is None]
        problems += [f"servo {i} is model {m}, expected {MODEL_NUMBER} (XM430-W350)"
                     for i, m in found.items() if m is not None and m != MODEL_NUMBER]
        if problems:
            raise ServoBusError(f"on {self.port_name}: " + "; ".join(problems))
        return found

    def _write(self, i: int, addr: int, size: int, value: int, what: str) -> None:
        fn = {1: self.ph.write1ByteTxRx, 2: self.ph.write2ByteTxRx, 4: self.ph.write4ByteTxRx}
        for _attempt in range(3):  # idempotent: a lost status packet is worth a retry
            r = self._call(fn[size], self.port, self.ids[i], addr, value)
            if r is not None and r[0] == COMM_SUCCESS:
                break
        if r is None or r[0] != COMM_SUCCESS:
            raise ServoBusError(f"servo {self.ids[i]}: writing {what} = {value} failed: "
                                f"{self._result_text(None if r is None else r[0])}")
        if r[1] & 0x7F:
            raise ServoBusError(f"servo {self.ids[i]}: writing {what} = {value} refused: "
                                f"{self.ph.getRxPacketError(r[1] & 0x7F)}")

    def configure(self, current_limit: int, position_p_gain: int = 800,
                  mode: int = MODE_CURRENT_BASED_POSITION,
                  goal_current: int | None = None) -> None:
        """Torque off, operating mode, current limit (raw, 2.69 mA), P gain, and the Goal
        Current (raw; default: the current limit). Raises on failure."""
        for i in range(len(self.ids)):
            self._write(i, ADDR_TORQUE_ENABLE, 1, 0, "torque enable")
            self._write(i, ADDR_OPERATING_MODE, 1, mode, "operating mode")
            self._write(i, ADDR_CURRENT_LIMIT, 2, int(current_limit), "current limit")
            self._write(i, ADDR_POSITION_P_GAIN, 2, int(position_p_gain), "position P gain")
            self._write(i, ADDR_GOAL_CURRENT, 2,
                        int(current_limit if goal_current is None else goal_current),
                        "goal current")

    def set_torque(self, enabled: bool, raise_on_error: bool = True) -> list[bool]:
        """Torque enable/disable every servo; returns per-servo success."""
        ok = []
        for i in range(len(self.ids)):
            try:
                self._write(i, ADDR_TORQUE_ENABLE, 1, int(bool(enabled)), "torque enable")
                ok.append(True)
            except ServoBusError as e:
                if raise_on_error:
                    raise
                self.last_error_text[i] = str(e)
                ok.append(False)
        return ok

    def reboot(self, dxl_id: int) -> bool:
        """Reboot one servo (clears a hardware error; torque comes back off)."""
        r = self._call(self.ph.reboot, self.port, dxl_id)
        return r is not None and r[0] == COMM_SUCCESS

    # --- cyclic I/O -------------------------------------------------------------------------------
    def _sync_write(self, address: int, size: int, values) -> bool:
        """Sync-write one signed little-endian `size`-byte value per servo at `address`; no reply
        expected. True when the packet went out."""
        gsw = GroupSyncWrite(self.port, self.ph, address, size)
        for dxl_id, v in zip(self.ids, values):
            gsw.addParam(dxl_id, list(int(v).to_bytes(size, "little", signed=True)))
        return self._call(gsw.txPacket) == COMM_SUCCESS

    def write_goal_positions(self, rad: Sequence[float]) -> bool:
        """Sync-write Goal Position (address 116, 4 bytes) of every servo; no reply expected."""
        return self._sync_write(ADDR_GOAL_POSITION, 4, self.rad_to_counts(rad))

    def write_goal_currents(self, units: Sequence[int]) -> bool:
        """Sync-write Goal Current (address 102, 2 bytes, raw 2.69 mA) of every servo; no
        reply expected."""
        return self._sync_write(ADDR_GOAL_CURRENT, 2, units)

    def read_state(self) -> ServoState:
        """Read present current/velocity/position (one rotated sync read, `STATE_READS`) and,
        when a reply carries the Alert bit, Hardware Error Status (70).

        Responsive servos are read every call; an unresponsive one (``max_consecutive_failures``
        in a row) is re-probed every ``reprobe_period`` s. Returns a copy; ``ok[i]`` says whether
        servo i gave an accepted reply this call (else its values are the last good ones).
        """
        n = len(self.ids)
        st = self._state
        st.ok[:] = False
        if not self._reopen_if_due():
            for i in range(n):
                self._fail(i, self.port_error_text or "port closed")
            return self._copy_state()
        now = self.clock()
        probe = [i for i in range(n) if not self.responsive[i]
                 and now - self._last_probe[i] >= self.reprobe_period]
        for i in probe:
            self._last_probe[i] = now
        idx = sorted(set(i for i in range(n) if self.responsive[i]) | set(probe))
        replies = self._sync_read(idx, STATE_READS, "state")
        alert = []
        for i, (err, data) in replies.items():
            data = data[-PRESENT_STATE_LENGTH:]
            cur = int.from_bytes(data[0:2], "little", signed=True)
            vel = int.from_bytes(data[2:6], "little", signed=True)
            pos = int.from_bytes(data[6:10], "little", signed=True)
            st.current[i] = self.directions[i] * cur * AMP_PER_CURRENT_UNIT
            st.velocity[i] = self.directions[i] * vel * RAD_S_PER_VELOCITY_UNIT
            st.position[i] = self.counts_to_rad([pos] * n)[i]
            st.ok[i] = True
            self.responsive[i] = True
            self._consecutive_failures[i] = 0
            self.last_good_time[i] = self.clock()
            if err & 0x80:
                alert.append(i)
            else:
                st.hardware_error[i] = 0
        if alert:
            for i, (_, data) in self._sync_read(alert, HARDWARE_ERROR_READS,
                                                "hardware error").items():
                st.hardware_error[i] = data[-1]
        for i in replies:
            bits = int(st.hardware_error[i])
            self.last_error_text[i] = (f"servo {self.ids[i]}: hardware error 0x{bits:02X} "
                                       f"({describe_hardware_error(bits)})" if bits else "")
        return self._copy_state()

    def _copy_state(self) -> ServoState:
        st = self._state
        return ServoState(st.position.copy(), st.velocity.copy(), st.current.copy(),
                          st.hardware_error.copy(), st.ok.copy())

    def _choose_shape(self, idx: list[int], shapes) -> tuple[tuple[int, int] | None, list[int]]:
        """A shape no servo of ``idx`` has outstanding (round robin), and the servos that can
        be asked with it (those with every shape outstanding wait out their late replies)."""
        now = self.clock()
        for i in idx:
            o = self._outstanding[i]
            for k in [k for k, t in o.items() if now - t > self.late_horizon]:
                del o[k]
        for step in range(len(shapes)):
            shape = shapes[(self._shape_counter + step) % len(shapes)]
            ask = [i for i in idx if shape not in self._outstanding[i]]
            if len(ask) == len(idx) or (step == len(shapes) - 1 and ask):
                self._shape_counter += step + 1
                return shape, ask
        return None, []

    def _sync_read(self, idx: list[int], shapes, what: str) -> dict[int, tuple[int, bytes]]:
        """One checked sync read of servos ``idx``: {i: (error byte, data)} of the accepted
        replies; every other servo of ``idx`` is failed (counted, text set)."""
        if not idx or self.port is None:
            return {}
        shape, ask = self._choose_shape(idx, shapes)
        for i in sorted(set(idx) - set(ask)):
            self._fail(i, f"{what} read skipped: replies still outstanding (late servo)")
        if shape is None:
            return {}
        addr, length = shape
        port, ph = self.port, self.ph
        sent = self.clock()
        want = {self.ids[i]: i for i in ask}
        got: dict[int, tuple[int, bytes]] = {}
        bad: dict[int, str] = {}
        corrupt = 0
        try:
            waiting = port.ser.in_waiting
            if waiting:  # a late reply: flush it (the SDK clears the input again on send)
                self.bytes_flushed += len(port.ser.read(waiting))
            result = ph.syncReadTx(port, addr, length, list(want), len(want), False)
            if result != COMM_SUCCESS:
                port.is_using = False
                for i in ask:
                    self._fail(i, f"{what} read not sent ({ph.getTxRxResult(result)})")
                return {}
            while len(got) + len(bad) < len(want):
                pkt, result = ph.rxPacket(port, False)
                if result == COMM_SUCCESS:
                    self._check_reply(pkt, length, want, got, bad)
                elif result == COMM_RX_CORRUPT and port.getTimeSinceStart() <= port.packet_timeout:
                    corrupt += 1  # CRC failed: its sender is unknown; keep waiting for the rest
                else:
                    if result == COMM_RX_CORRUPT:
                        corrupt += 1
                    break
            port.is_using = False
        except Exception as e:  # pyserial / OSError: the device vanished
            self._lost(e)
            got = {}
        self.corrupt_replies += corrupt
        for i in ask:
            if i in got:
                self._outstanding[i].pop(shape, None)
                continue
            self._outstanding[i][shape] = sent
            if i in bad:
                self.replies_dropped[i] += 1
                self._fail(i, f"{what} reply dropped: {bad[i]}")
            elif self.port is None:
                self._fail(i, self.port_error_text)
            else:
                self._fail(i, f"no valid {what} reply within {self.timeout_ms:g} ms"
                              + (f" ({corrupt} corrupt packet(s))" if corrupt else ""))
        return got

    def _check_reply(self, pkt, length: int, want: dict[int, int], got: dict, bad: dict) -> None:
        """Accept a CRC-checked, de-stuffed status packet into ``got`` or record why not."""
        dxl_id = pkt[4]
        i = want.get(dxl_id)
        if i is None:
            self.foreign_replies += 1
            return
        if i in got or i in bad:
            got.pop(i, None)
            bad[i] = "a second reply in one request"
            return
        n = pkt[5] | pkt[6] << 8
        if pkt[7] != 0x55 or n != length + _STATUS_OVERHEAD or len(pkt) < 7 + n:
            bad[i] = (f"reply with {n - _STATUS_OVERHEAD} data bytes to a read of {length} "
                      "(late or short)")
            return
        err = pkt[8]
        if err & 0x7F:
            bad[i] = f"error byte 0x{err:02X} ({self.ph.getRxPacketError(err & 0x7F)})"
            return
        got[i] = (err, bytes(pkt[9:9 + length]))

    def read_torque_enabled(self) -> list[bool | None]:
        """Torque Enable (address 64) of each servo, None if it did not answer."""
        out = []
        for dxl_id in self.ids:
            r = self._call(self.ph.read1ByteTxRx, self.port, dxl_id, ADDR_TORQUE_ENABLE)
            out.append(bool(r[0]) if r is not None and r[1] == COMM_SUCCESS and not r[2] & 0x7F
                       else None)
        return out

    def read_hardware_errors(self) -> list[int | None]:
        """Hardware Error Status (address 70) of each servo, None if it did not answer."""
        out = []
        for dxl_id in self.ids:
            r = self._call(self.ph.read1ByteTxRx, self.port, dxl_id, ADDR_HARDWARE_ERROR_STATUS)
            out.append(r[0] if r is not None and r[1] == COMM_SUCCESS else None)
        return out
