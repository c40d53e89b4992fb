"""Emulated Dynamixel XM430-W350-R servos (Protocol 2.0) behind a pseudo-terminal.

Each servo has a byte-addressed control table with the e-manual addresses, sizes, defaults and
access rules (EEPROM, addresses 0..63, writable only with torque off). Supported instructions:
ping (0x01), read (0x02), write (0x03), reboot (0x08), sync read (0x82), sync write (0x83),
bulk read (0x92), bulk write (0x93). Instruction packets are parsed unstuffed (the Python SDK
never stuffs what it sends); status packets are byte-stuffed (`FF FF FD` -> `FF FF FD FD`).

Motion: a background thread advances each servo every ``physics_period`` s. The default internal
motor model moves present position toward goal position at the profile velocity (or velocity
limit), with current proportional to the position error, clamped by the current limit (and goal
current in mode 5). ``set_physics(callback)`` replaces it, e.g. with the simulated station:
``callback(inputs: list[ServoPhysicsInput]) -> list[ServoPhysicsOutput]`` in SI units.

Fault injection: ``corrupt_replies``, ``drop_replies``, ``set_silent``, ``set_hardware_error``
(sets Hardware Error Status, the alert bit 0x80 in every status error byte, and torque off),
``close_port`` / ``reopen_port``, and the per-servo reply faults of ``set_fault(dxl_id, kind,
value)`` (`REPLY_FAULTS`): ``late`` (every reply sent ``value`` s late), ``short`` (the last
parameter byte left out, length and CRC consistent), ``badcrc`` (a wrong CRC), ``bitflip`` (one
random bit flipped after the header), ``foreign`` (the reply carries another ID). ``apply_fault``
takes the ``drake-hand emulate --fault`` syntax (`parse_fault`).
"""

from __future__ import annotations

import random
import struct
import threading
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from crc import Calculator, Configuration

from drake_hand.emulation.pty_port import PtyEmulator, PtyPort
from drake_hand.hardware.xm430 import (
    ADDR_HARDWARE_ERROR_STATUS,
    ADDR_ID,
    ADDR_OPERATING_MODE,
    ADDR_TORQUE_ENABLE,
    AMP_PER_CURRENT_UNIT,
    CONTROL_TABLE,
    COUNTS_PER_REV,
    EEPROM_END,
    FIRMWARE_VERSION,
    ITEMS,
    OPERATING_MODES,
    RAD_PER_COUNT,
    RAD_S_PER_VELOCITY_UNIT,
    TABLE_SIZE,
)

# --- Protocol 2.0 constants -------------------------------------------------------------------
HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
INST_PING, INST_READ, INST_WRITE, INST_REBOOT = 0x01, 0x02, 0x03, 0x08
INST_SYNC_READ, INST_SYNC_WRITE, INST_BULK_READ, INST_BULK_WRITE = 0x82, 0x83, 0x92, 0x93
INST_STATUS = 0x55
ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC, ERR_DATA_RANGE = 1, 2, 3, 4
ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = 5, 6, 7
ERR_ALERT = 0x80

_ITEM_AT = {it[1]: it for it in CONTROL_TABLE}

_DXL_CRC = Calculator(Configuration(width=16, polynomial=0x8005, init_value=0, final_xor_value=0,
                                    reverse_input=False, reverse_output=False), optimized=True)


def dxl_crc(data: bytes) -> int:
    """Protocol 2.0 CRC-16 (poly 0x8005, not reflected, init 0) of ``data``."""
    return _DXL_CRC.checksum(bytes(data))


def stuff(body: bytes) -> bytes:
    """Byte-stuff instruction..params: every ``FF FF FD`` is followed by an extra ``FD``."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def make_packet(dxl_id: int, body: bytes, stuffing: bool = True) -> bytes:
    """Complete packet: header, ID, length, ``body`` (instruction onward, stuffed), CRC."""
    body = stuff(body) if stuffing else bytes(body)
    head = HEADER + bytes((dxl_id,)) + struct.pack("<H", len(body) + 2) + body
    return head + struct.pack("<H", dxl_crc(head))


def status_packet(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    """A status packet (instruction 0x55) with its error byte and parameters, byte-stuffed."""
    return make_packet(dxl_id, bytes((INST_STATUS, error & 0xFF)) + bytes(params))


def destuff(body: bytes) -> bytes:
    """Undo `stuff`: drop the ``FD`` that follows every ``FF FF FD``."""
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if body[i] == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF \
                and i + 1 < len(body) and body[i + 1] == 0xFD:
            i += 1
        i += 1
    return bytes(out)


#: Reply faults of `ServoEmulator.set_fault` (see the module docstring).
REPLY_FAULTS = ("late", "short", "badcrc", "bitflip", "foreign")
#: The ID a ``foreign`` reply carries instead of the servo's own.
FOREIGN_ID = 0xFC


def parse_duration(text: str) -> float:
    """'60ms' / '0.06s' / '0.06' -> seconds (ValueError if not a finite non-negative number)."""
    t = text.strip().lower()
    scale = 1.0
    for suffix, k in (("ms", 1e-3), ("us", 1e-6), ("s", 1.0)):
        if t.endswith(suffix):
            t, scale = t[: -len(suffix)], k
            break
    v = float(t) * scale
    if not (v >= 0.0 and v < float("inf")):
        raise ValueError(f"{text!r} is not a non-negative duration")
    return v


def rad_to_counts(rad: float) -> int:
    """Motor angle (rad) -> position counts (4096 per revolution), rounded."""
    return int(round(rad / RAD_PER_COUNT))


def counts_to_rad(counts: int) -> float:
    """Position counts -> motor angle (rad)."""
    return counts * RAD_PER_COUNT


@dataclass(frozen=True)
class ServoPhysicsInput:
    """What the physics callback sees of one servo (SI units; rad of the motor shaft)."""

    dxl_id: int
    goal_position: float  # rad
    present_position: float  # rad, the previous output
    torque_enabled: bool
    operating_mode: int
    current_limit: float  # A, min(current limit, |goal current|) in mode 5
    position_p_gain: int  # raw control-table value (P = value / 128)
    max_velocity: float  # rad/s, from profile velocity (or velocity limit if 0)
    dt: float  # s since the previous call


@dataclass(frozen=True)
class ServoPhysicsOutput:
    """What the physics callback returns for one servo."""

    position: float  # rad
    velocity: float  # rad/s
    current: float  # A


PhysicsCallback = Callable[[Sequence[ServoPhysicsInput]], Sequence[ServoPhysicsOutput]]

#: Internal model: current = CURRENT_PER_COUNT * (P / 800) * error_counts (raw units).
CURRENT_PER_COUNT = 2.0


def internal_motor_model(inputs: Sequence[ServoPhysicsInput]) -> list[ServoPhysicsOutput]:
    """Default motor model: rate-limited tracking of the goal, current proportional to error."""
    out = []
    for s in inputs:
        if not s.torque_enabled:
            out.append(ServoPhysicsOutput(s.present_position, 0.0, 0.0))
            continue
        err = s.goal_position - s.present_position
        step = max(-s.max_velocity * s.dt, min(s.max_velocity * s.dt, err))
        pos = s.present_position + step
        gain = CURRENT_PER_COUNT * AMP_PER_CURRENT_UNIT * s.position_p_gain / 800.0 / RAD_PER_COUNT
        current = max(-s.current_limit, min(s.current_limit, gain * (s.goal_position - pos)))
        out.append(ServoPhysicsOutput(pos, step / s.dt if s.dt > 0 else 0.0, current))
    return out


class EmulatedServo:
    """One XM430-W350-R control table and its instruction semantics (no I/O)."""

    def __init__(self, dxl_id: int):
        self.table = bytearray(TABLE_SIZE)
        self.reset_table()
        self.set("id", dxl_id)
        self.position_rad = 0.0  # exact present position kept for the physics model

    def reset_table(self) -> None:
        for name, (addr, size, default, *_rest) in ITEMS.items():
            self.set(name, default)

    @property
    def dxl_id(self) -> int:
        return self.table[ADDR_ID]

    def get(self, name: str) -> int:
        addr, size, _, _, signed, _, _ = ITEMS[name]
        return int.from_bytes(self.table[addr:addr + size], "little", signed=signed)

    def set(self, name: str, value: int) -> None:
        addr, size, _, _, signed, _, _ = ITEMS[name]
        if not signed and value < 0:
            value &= (1 << (8 * size)) - 1
        self.table[addr:addr + size] = int(value).to_bytes(size, "little", signed=signed)

    @property
    def hardware_error(self) -> int:
        return self.table[ADDR_HARDWARE_ERROR_STATUS]

    def error_byte(self, error: int = 0) -> int:
        return error | (ERR_ALERT if self.hardware_error else 0)

    def read(self, addr: int, length: int) -> tuple[int, bytes]:
        """(error, data) of a read of ``length`` bytes at ``addr``."""
        if length < 0 or addr + length > TABLE_SIZE:
            return self.error_byte(ERR_DATA_RANGE), b""
        return self.error_byte(), bytes(self.table[addr:addr + length])

    def write(self, addr: int, data: bytes) -> int:
        """Apply a write; returns the status error byte. All-or-nothing."""
        if not data or addr + len(data) > TABLE_SIZE:
            return self.error_byte(ERR_DATA_RANGE)
        torque_on = self.table[ADDR_TORQUE_ENABLE] != 0
        new = bytearray(self.table)
        new[addr:addr + len(data)] = data
        touched = [it for it in CONTROL_TABLE if it[1] < addr + len(data) and addr < it[1] + it[2]]
        for name, iaddr, size, _, writable, signed, lo, hi in touched:
            if not writable or (iaddr < EEPROM_END and torque_on and name != "torque_enable"):
                return self.error_byte(ERR_ACCESS)
            if iaddr < addr or iaddr + size > addr + len(data):
                return self.error_byte(ERR_DATA_LENGTH)  # partial item write
            value = int.from_bytes(new[iaddr:iaddr + size], "little", signed=signed)
            if lo is not None and not lo <= value <= hi:
                return self.error_byte(ERR_DATA_RANGE)
            if name == "operating_mode" and value not in OPERATING_MODES:
                return self.error_byte(ERR_DATA_RANGE)
            if name == "goal_position" and self._mode_of(new) == 3:
                mn, mx = (int.from_bytes(new[a:a + 4], "little") for a in (52, 48))
                if not mn <= value <= mx:
                    return self.error_byte(ERR_DATA_LIMIT)
            if name == "torque_enable" and value and self.hardware_error:
                return self.error_byte(ERR_RESULT_FAIL)
        self.table[:] = new
        return self.error_byte()

    @staticmethod
    def _mode_of(table: bytearray) -> int:
        return table[ADDR_OPERATING_MODE]

    def reboot(self) -> None:
        """Clear the hardware error, torque off, RAM to defaults; keeps the shaft position."""
        eeprom = bytes(self.table[:EEPROM_END])
        self.reset_table()
        self.table[:EEPROM_END] = eeprom
        self.set_present(self.position_rad, 0.0, 0.0)
        self.set("goal_position", self.get("present_position"))

    def physics_input(self, dt: float) -> ServoPhysicsInput:
        limit = self.get("current_limit")
        mode = self.get("operating_mode")
        if mode == 5:
            limit = min(limit, abs(self.get("goal_current")))
        vel = self.get("profile_velocity") or self.get("velocity_limit")
        return ServoPhysicsInput(
            dxl_id=self.dxl_id, goal_position=counts_to_rad(self.get("goal_position")),
            present_position=self.position_rad, torque_enabled=bool(self.get("torque_enable")),
            operating_mode=mode, current_limit=limit * AMP_PER_CURRENT_UNIT,
            position_p_gain=self.get("position_p_gain"),
            max_velocity=vel * RAD_S_PER_VELOCITY_UNIT, dt=dt)

    def set_present(self, position: float, velocity: float, current: float) -> None:
        """Write present position (rad), velocity (rad/s), current (A) into the table."""
        self.position_rad = float(position)
        counts = rad_to_counts(position)
        if self.get("operating_mode") == 3:  # position mode reports 0..4095 (one turn)
            counts %= COUNTS_PER_REV
        self.set("present_position", max(-2**31, min(2**31 - 1, counts)))
        self.set("present_velocity", int(round(velocity / RAD_S_PER_VELOCITY_UNIT)))
        self.set("present_current", max(-32768, min(32767, int(round(
            current / AMP_PER_CURRENT_UNIT)))))
        moving = abs(self.get("goal_position") - counts) > self.get("moving_threshold")
        self.set("moving", int(moving))


class ServoEmulator(PtyEmulator):
    """A Protocol 2.0 bus with emulated XM430-W350-R servos on one pty, served by a thread.

    ``ServoEmulator(ids=(1, 2))``; ``start()``; open ``path`` with dynamixel_sdk; ``stop()``.
    Also a context manager.
    """

    thread_name = "servo-emulator"

    def __init__(self, ids: Sequence[int] = (1, 2), link_path: str | None = None,
                 physics_period: float = 0.005, seed: int = 0):
        self.servos = {i: EmulatedServo(i) for i in ids}
        self.port = PtyPort(link_path)
        self.physics_period = physics_period
        self._physics: PhysicsCallback = internal_motor_model
        self._lock = threading.RLock()
        self._rng = random.Random(seed)
        self._init_life_cycle()
        self._buf = bytearray()
        self._buf_time = 0.0
        self._corrupt = 0
        self._drop: dict[int, int] = {}
        self._silent: set[int] = set()
        self._faults: dict[int, dict[str, float]] = {}  # id -> {kind: value}
        self._late_queue: list[tuple[float, bytes]] = []  # (due time.monotonic(), packet)
        self.faulted_replies = 0  # replies altered / delayed by set_fault
        self.packets_received = 0
        self.crc_errors = 0
        self.instructions: list[int] = []  # recent instruction codes (last 100), for tests

    # --- life cycle -----------------------------------------------------------------------
    @property
    def path(self) -> str:
        """Device path to open (the link path if given, else /dev/pts/N)."""
        return self.port.path

    # --- hooks and fault injection ---------------------------------------------------------
    def set_physics(self, callback: PhysicsCallback | None) -> None:
        """Drive present position/velocity/current with ``callback`` (None = internal model).

        Called from the emulator thread every ``physics_period`` s with one ServoPhysicsInput per
        servo (in ID order); must return one ServoPhysicsOutput per input, quickly.
        """
        with self._lock:
            self._physics = callback or internal_motor_model

    def set_hardware_error(self, dxl_id: int, bits: int) -> None:
        """Set Hardware Error Status bits (e.g. 0x20 overload); torque goes off (a reboot clears)."""
        with self._lock:
            s = self.servos[dxl_id]
            s.table[ADDR_HARDWARE_ERROR_STATUS] = bits & 0xFF
            if bits:
                s.set("torque_enable", 0)

    def corrupt_replies(self, n: int) -> None:
        """Flip one random bit in each of the next ``n`` status packets."""
        with self._lock:
            self._corrupt += n

    def drop_replies(self, dxl_id: int, n: int) -> None:
        """Servo ``dxl_id`` ignores the next ``n`` instructions addressed to it."""
        with self._lock:
            self._drop[dxl_id] = self._drop.get(dxl_id, 0) + n

    def set_silent(self, dxl_id: int, silent: bool = True) -> None:
        """Servo ``dxl_id`` disappears from the bus (no replies, ignores writes) while silent."""
        with self._lock:
            (self._silent.add if silent else self._silent.discard)(dxl_id)

    def set_fault(self, dxl_id: int, kind: str, value: float = 1.0) -> None:
        """Persistent reply fault of servo ``dxl_id`` (`REPLY_FAULTS`); value 0 clears it.
        ``late``: value = delay, s. The others: any non-zero value turns them on."""
        if kind not in REPLY_FAULTS:
            raise ValueError(f"unknown servo fault {kind!r}: expected one of {REPLY_FAULTS}")
        if dxl_id not in self.servos:
            raise ValueError(f"no servo {dxl_id} on this bus (IDs {sorted(self.servos)})")
        with self._lock:
            f = self._faults.setdefault(dxl_id, {})
            if value:
                f[kind] = float(value)
            else:
                f.pop(kind, None)

    def clear_faults(self) -> None:
        """End every reply fault and every silence (and drop replies still waiting to be sent
        late)."""
        with self._lock:
            self._faults.clear()
            self._silent.clear()
            self._late_queue.clear()

    def close_port(self) -> None:
        """The device vanishes (both pty sides closed, link removed)."""
        self.port.close()

    def reopen_port(self) -> None:
        """A fresh pty (same link path, if one was given)."""
        with self._lock:
            self._buf.clear()
        self.port.reopen()

    def set_position(self, dxl_id: int, position: float) -> None:
        """Teleport servo ``dxl_id`` to ``position`` rad (e.g. the initial state)."""
        with self._lock:
            self.servos[dxl_id].set_present(position, 0.0, 0.0)

    # --- thread -------------------------------------------------------------------------------
    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            wait = min(self.physics_period, 0.01)
            with self._lock:
                if self._late_queue:
                    wait = max(0.0, min(wait, self._late_queue[0][0] - time.monotonic()))
            data = self.port.read(wait)
            self._send_due()
            if data is None:  # port closed: wait for reopen
                time.sleep(0.01)
            elif data:
                self._on_bytes(data)
            now = time.monotonic()
            if now - last >= self.physics_period:
                self._step_physics(now - last)
                last = now

    def _step_physics(self, dt: float) -> None:
        with self._lock:
            servos = [self.servos[i] for i in sorted(self.servos)]
            outputs = self._physics([s.physics_input(dt) for s in servos])
            for s, o in zip(servos, outputs):
                s.set_present(o.position, o.velocity, o.current)
                tick = (s.get("realtime_tick") + int(dt * 1000)) % 32768
                s.set("realtime_tick", tick)

    def _on_bytes(self, data: bytes) -> None:
        now = time.monotonic()
        if self._buf and now - self._buf_time > 0.1:
            self._buf.clear()  # a stale partial packet: drop it
        self._buf += data
        self._buf_time = now
        while True:
            start = self._buf.find(HEADER)
            if start < 0:
                del self._buf[:max(0, len(self._buf) - 3)]
                return
            del self._buf[:start]
            if len(self._buf) < 7:
                return
            length = struct.unpack_from("<H", self._buf, 5)[0]
            if length < 3 or length > 1024:
                del self._buf[:1]
                continue
            total = 7 + length
            if len(self._buf) < total:
                return
            packet = bytes(self._buf[:total])
            del self._buf[:total]
            self._handle_packet(packet)

    def _handle_packet(self, packet: bytes) -> None:
        dxl_id, inst = packet[4], packet[7]
        params = packet[8:-2]
        with self._lock:
            self.packets_received += 1
            self.instructions = (self.instructions + [inst])[-100:]
            if dxl_crc(packet[:-2]) != struct.unpack("<H", packet[-2:])[0]:
                self.crc_errors += 1
                if dxl_id in self.servos:
                    self._reply([status_packet(dxl_id, self.servos[dxl_id].error_byte(ERR_CRC))])
                return
            replies = self._execute(dxl_id, inst, params)
        self._reply(replies)

    def _active(self, dxl_id: int) -> EmulatedServo | None:
        """The servo if present and listening (consumes one dropped reply)."""
        s = self.servos.get(dxl_id)
        if s is None or dxl_id in self._silent:
            return None
        if self._drop.get(dxl_id, 0) > 0:
            self._drop[dxl_id] -= 1
            return None
        return s

    def _targets(self, dxl_id: int) -> list[EmulatedServo]:
        if dxl_id == BROADCAST_ID:
            return [s for i in sorted(self.servos) if (s := self._active(i)) is not None]
        s = self._active(dxl_id)
        return [s] if s is not None else []

    def _execute(self, dxl_id: int, inst: int, p: bytes) -> list[bytes]:
        bcast = dxl_id == BROADCAST_ID
        if inst == INST_PING:
            return [status_packet(s.dxl_id, s.error_byte(),
                                  struct.pack("<HB", s.get("model_number"), FIRMWARE_VERSION))
                    for s in self._targets(dxl_id)]
        if inst == INST_READ:
            out = []
            for s in self._targets(dxl_id):
                if len(p) != 4:
                    out.append(status_packet(s.dxl_id, s.error_byte(ERR_DATA_LENGTH)))
                    continue
                addr, length = struct.unpack("<HH", p)
                err, data = s.read(addr, length)
                out.append(status_packet(s.dxl_id, err, data))
            return [] if bcast else out
        if inst == INST_WRITE:
            out = []
            for s in self._targets(dxl_id):
                err = (s.error_byte(ERR_DATA_LENGTH) if len(p) < 3
                       else s.write(struct.unpack_from("<H", p)[0], p[2:]))
                out.append(status_packet(s.dxl_id, err))
            return [] if bcast else out
        if inst == INST_REBOOT:
            out = []
            for s in self._targets(dxl_id):
                s.reboot()
                out.append(status_packet(s.dxl_id, s.error_byte()))
            return [] if bcast else out
        if inst in (INST_SYNC_READ, INST_SYNC_WRITE, INST_BULK_READ, INST_BULK_WRITE):
            if not bcast:
                return []
            return self._group(inst, p)
        return [status_packet(s.dxl_id, s.error_byte(ERR_INSTRUCTION))
                for s in ([] if bcast else self._targets(dxl_id))]

    def _group(self, inst: int, p: bytes) -> list[bytes]:
        out: list[bytes] = []
        if inst == INST_SYNC_READ and len(p) >= 4:
            addr, length = struct.unpack_from("<HH", p)
            for i in p[4:]:
                s = self._active(i)
                if s is not None:
                    out.append(status_packet(i, *s.read(addr, length)))
        elif inst == INST_SYNC_WRITE and len(p) >= 4:
            addr, length = struct.unpack_from("<HH", p)
            for k in range(4, len(p) - length, length + 1):
                s = self._active(p[k])
                if s is not None:
                    s.write(addr, p[k + 1:k + 1 + length])
        elif inst == INST_BULK_READ:
            for k in range(0, len(p) - 4, 5):
                i, addr, length = struct.unpack_from("<BHH", p, k)
                s = self._active(i)
                if s is not None:
                    out.append(status_packet(i, *s.read(addr, length)))
        elif inst == INST_BULK_WRITE:
            k = 0
            while k + 5 <= len(p):
                i, addr, length = struct.unpack_from("<BHH", p, k)
                s = self._active(i)
                if s is not None:
                    s.write(addr, p[k + 5:k + 5 + length])
                k += 5 + length
        return out

    def _reply(self, packets: list[bytes]) -> None:
        for pkt in packets:
            with self._lock:
                pkt, delay = self._apply_faults(pkt)
                if self._corrupt > 0:
                    self._corrupt -= 1
                    pkt = self._flip_bit(pkt)
                if delay > 0:
                    self._late_queue.append((time.monotonic() + delay, pkt))
                    self._late_queue.sort(key=lambda e: e[0])
                    continue
            self.port.write(pkt)

    def _flip_bit(self, pkt: bytes) -> bytes:
        b = bytearray(pkt)
        k = self._rng.randrange(4, len(b))  # keep the header so the SDK sees a packet
        b[k] ^= 1 << self._rng.randrange(8)
        return bytes(b)

    def _apply_faults(self, pkt: bytes) -> tuple[bytes, float]:
        """The packet as the faults of its servo make it, and its delay (s)."""
        f = self._faults.get(pkt[4])
        if not f:
            return pkt, 0.0
        self.faulted_replies += 1
        dxl_id, body = pkt[4], destuff(pkt[7:-2])
        if "short" in f and len(body) > 2:
            pkt = make_packet(dxl_id, body[:-1])
        if "foreign" in f:
            pkt = make_packet(FOREIGN_ID, destuff(pkt[7:-2]))
        if "badcrc" in f:
            pkt = pkt[:-2] + bytes((pkt[-2] ^ 0xFF, pkt[-1]))
        if "bitflip" in f:
            pkt = self._flip_bit(pkt)
        return pkt, f.get("late", 0.0)

    def _send_due(self) -> None:
        now = time.monotonic()
        with self._lock:
            due = [p for t, p in self._late_queue if t <= now]
            self._late_queue = [(t, p) for t, p in self._late_queue if t > now]
        for pkt in due:
            self.port.write(pkt)
