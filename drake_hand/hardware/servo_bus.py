"""A thin layer over dynamixel_sdk for the hand's two XM430-W350-R servos (Protocol 2.0).

Motor angle convention (docs/architecture.md): rad of the motor shaft, winding = positive.
``motor_rad = direction * (counts * 2 pi / 4096 - zero_offset)``; positions are multi-turn
(current-based position mode 5 allows +-256 rev). Currents in A (2.69 mA per unit), velocities
in rad/s (0.229 rpm per unit). Arrays are ordered like ``ids`` (left, right).

Every method catches port exceptions (a vanished device) and reports them as comm failures;
nothing here raises during normal operation except ``open()`` / ``check()``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from dynamixel_sdk import (
    COMM_SUCCESS,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from drake_hand.hardware.xm430 import (
    ADDR_CURRENT_LIMIT,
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
                 timeout_ms: float = 34.0, reprobe_period: float = 0.5):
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
        except Exception:  # serial exceptions / OSError when the device vanished
            self.port.is_using = False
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
            r = self._call(self.ph.ping, self.port, dxl_id)
            found[dxl_id] = r[0] if r is not None and r[1] == COMM_SUCCESS else None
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
        r = self._call(fn[size], self.port, self.ids[i], addr, value)
        if r is None or r[0] != COMM_SUCCESS:
            raise ServoBusError(f"servo {self.ids[i]}: writing {what} = {value} failed: "
                                f"{self._result_text(None if r is None else r[0])}")
        if r[1] & 0x7F:
            raise ServoBusError(f"servo {self.ids[i]}: writing {what} = {value} refused: "
                                f"{self.ph.getRxPacketError(r[1] & 0x7F)}")

    def configure(self, current_limit: int, position_p_gain: int = 800,
                  mode: int = MODE_CURRENT_BASED_POSITION) -> None:
        """Torque off, operating mode, current limit (raw, 2.69 mA), P gain. Raises on failure."""
        for i in range(len(self.ids)):
            self._write(i, ADDR_TORQUE_ENABLE, 1, 0, "torque enable")
            self._write(i, ADDR_OPERATING_MODE, 1, mode, "operating mode")
            self._write(i, ADDR_CURRENT_LIMIT, 2, int(current_limit), "current limit")
            self._write(i, ADDR_POSITION_P_GAIN, 2, int(position_p_gain), "position P gain")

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
    def write_goal_positions(self, rad: Sequence[float]) -> bool:
        """Sync-write Goal Position (address 116, 4 bytes) of every servo; no reply expected."""
        gsw = GroupSyncWrite(self.port, self.ph, ADDR_GOAL_POSITION, 4)
        for dxl_id, c in zip(self.ids, self.rad_to_counts(rad)):
            gsw.addParam(dxl_id, list(int(c).to_bytes(4, "little", signed=True)))
        r = self._call(gsw.txPacket)
        return r == COMM_SUCCESS

    def read_state(self) -> ServoState:
        """Read present current/velocity/position (126..135) and Hardware Error Status (70).

        Responsive servos are read with one GroupSyncRead; if that fails each is read alone to
        find the culprit. An unresponsive servo is re-probed every ``reprobe_period`` s. Returns
        a copy; ``ok[i]`` says whether servo i answered this cycle.
        """
        n = len(self.ids)
        st = self._state
        st.ok[:] = False
        now = time.monotonic()
        probe = [i for i in range(n) if not self.responsive[i]
                 and now - self._last_probe[i] >= self.reprobe_period]
        for i in probe:
            self._last_probe[i] = now
        active = [i for i in range(n) if self.responsive[i]]
        raw: dict[int, bytes] = {}
        if active:
            gsr = GroupSyncRead(self.port, self.ph, ADDR_PRESENT_CURRENT, PRESENT_STATE_LENGTH)
            for i in active:
                gsr.addParam(self.ids[i])
            r = self._call(gsr.txRxPacket)
            if r == COMM_SUCCESS:
                for i in active:
                    raw[i] = bytes(gsr.data_dict[self.ids[i]])
            else:
                probe = sorted(set(probe) | set(active))
        for i in probe:
            r = self._call(self.ph.readTxRx, self.port, self.ids[i], ADDR_PRESENT_CURRENT,
                           PRESENT_STATE_LENGTH)
            if r is not None and r[1] == COMM_SUCCESS and len(r[0]) == PRESENT_STATE_LENGTH:
                raw[i] = bytes(r[0])
                self.responsive[i] = True
                self._consecutive_failures[i] = 0
            else:
                self._fail(i, f"no reply ({self._result_text(None if r is None else r[1])})")
        for i, data in raw.items():
            cur = int.from_bytes(data[0:2], "little", signed=True)
            vel = int.from_bytes(data[2:6], "little", signed=True)
            pos = int.from_bytes(data[6:10], "little", signed=True)
            st.current[i] = self.directions[i] * cur * AMP_PER_CURRENT_UNIT
            st.velocity[i] = self.directions[i] * vel * RAD_S_PER_VELOCITY_UNIT
            st.position[i] = self.counts_to_rad([pos] * n)[i]
            st.ok[i] = True
            self._consecutive_failures[i] = 0
        self._read_hardware_errors([i for i in raw])
        for i in raw:
            if st.ok[i]:
                bits = int(st.hardware_error[i])
                self.last_error_text[i] = (
                    f"servo {self.ids[i]}: hardware error 0x{bits:02X} "
                    f"({describe_hardware_error(bits)})" if bits else "")
        return ServoState(st.position.copy(), st.velocity.copy(), st.current.copy(),
                          st.hardware_error.copy(), st.ok.copy())

    def _read_hardware_errors(self, idx: list[int]) -> None:
        if not idx:
            return
        gsr = GroupSyncRead(self.port, self.ph, ADDR_HARDWARE_ERROR_STATUS, 1)
        for i in idx:
            gsr.addParam(self.ids[i])
        if self._call(gsr.txRxPacket) == COMM_SUCCESS:
            for i in idx:
                self._state.hardware_error[i] = gsr.data_dict[self.ids[i]][0]
            return
        for i in idx:
            r = self._call(self.ph.read1ByteTxRx, self.port, self.ids[i],
                           ADDR_HARDWARE_ERROR_STATUS)
            if r is not None and r[1] == COMM_SUCCESS:
                self._state.hardware_error[i] = r[0]
            else:
                self._state.ok[i] = False
                self._fail(i, f"no reply to hardware error read "
                              f"({self._result_text(None if r is None else r[1])})")

    def read_hardware_errors(self) -> list[int | None]:
        """Hardware Error Status (address 70) of each servo, None if it did not answer."""
        out = []
        for dxl_id in self.ids:
            r = self._call(self.ph.read1ByteTxRx, self.port, dxl_id, ADDR_HARDWARE_ERROR_STATUS)
            out.append(r[0] if r is not None and r[1] == COMM_SUCCESS else None)
        return out
