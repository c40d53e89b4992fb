"""The hand hardware driver: servos + board <-> LCM.

Each ``step()``: decide the motor goals and brake states from the newest command and the clock,
write them, poll the board, read the servos (deciding again if the command expired meanwhile),
and publish ``hand_status_t`` on the status channel when a status period has elapsed.
``run()`` calls ``step()`` at the status rate (and at the moment the command expires) until
``stop()`` or Ctrl-C, then ``shutdown()`` (torque off, ports closed).

Commands are stamped when they arrive: with a python ``lcm.LCM`` (``run()``), a receive thread
handles the command channel and stamps each command with ``clock()`` in the handler; otherwise
(e.g. `DrakeLcmAdapter`) ``step()`` handles the queue first.

Safety:
- no valid command for ``command_timeout`` s (or none yet) => safe state: the motors hold the
  position they had on entering it and the brakes go to ``safe_brakes``; a fresh command ends it.
  It is entered by the first decision after ``arrival + command_timeout``: at most one status
  period later when the servo reads fit in a period (decisions are made at the start of every
  step, after the servo reads, and ``run()`` schedules a step at the expiry).
- commanded motor positions are clamped to the motor limits (``command_clamped`` flags), the
  Goal Current factor to [1, servo.current_boost_max] (``current_factor_clamped``); the safe
  state returns the Goal Current to the nominal ``current_limit``.
- no message can stop the driver: a command that does not decode (truncated, wrong fingerprint,
  wrong length, garbage) or has non-finite goals or non-0/1 brakes is refused, counted in
  ``commands_rejected`` and its reason kept in ``last_rejection`` (both in hand_status_t).
- servo replies are checked before they become values (`ServoBus`); a servo without an accepted
  reply for ``servo_stale_timeout`` s is not fresh, its last good values are kept.
- servo hardware errors and silent servos are flagged (``fault_text`` names the ID and bits).
- a vanished board or Dynamixel port is reopened with back-off (``board_reconnect_min`` doubling
  to ``board_reconnect_max``); after a Dynamixel reconnect the servos are configured again if
  they lost their torque; status keeps publishing meanwhile.
Orderings and units: docs/architecture.md (rad, A, mm; joints/brakes left_j0..right_j2).
"""

from __future__ import annotations

import math
import select
import struct
import threading
import time
from dataclasses import dataclass
from typing import Callable

import lcm as lcm_module
import numpy as np

from drake_hand.hardware.board_link import BoardLink
from drake_hand.hardware.board_protocol import ENCODER_COUNTS_PER_REV
from drake_hand.hardware.config import HardwareConfig, ServoConfig
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t
from drake_hand.hardware.servo_bus import (
    ServoBus,
    ServoBusError,
    describe_hardware_error,
)



def counts_to_joint_angles(counts, zero_offsets, directions) -> np.ndarray:
    """Raw 12-bit encoder counts -> joint angles, rad, wrapped to [-pi, pi)."""
    d = (np.asarray(counts, float) - np.asarray(zero_offsets, float)) % ENCODER_COUNTS_PER_REV
    d = np.where(d >= ENCODER_COUNTS_PER_REV / 2, d - ENCODER_COUNTS_PER_REV, d)
    return np.asarray(directions, float) * d * (2.0 * math.pi / ENCODER_COUNTS_PER_REV)


@dataclass
class _Command:
    motor_position: np.ndarray  # rad, clamped
    brakes: np.ndarray  # 0/1
    clamped: np.ndarray  # bool per motor
    current_factor: np.ndarray  # Goal Current / servo.current_limit, clamped
    factor_clamped: np.ndarray  # bool per motor
    utime: int
    arrival: float  # driver clock, s


_COMMAND_SIZE = len(hand_command_t().encode())
_COMMAND_FINGERPRINT = hand_command_t._get_packed_fingerprint()


def decode_command(data: bytes) -> hand_command_t:
    """Decode a hand_command_t; raises ValueError with a one-line reason for anything else."""
    data = bytes(data)
    if len(data) >= 8 and data[:8] != _COMMAND_FINGERPRINT:
        raise ValueError(f"wrong fingerprint {data[:8].hex()} (not a hand_command_t)")
    if len(data) != _COMMAND_SIZE:
        raise ValueError(f"{len(data)} bytes, a hand_command_t has {_COMMAND_SIZE} "
                         f"({'truncated' if len(data) < _COMMAND_SIZE else 'trailing bytes'})")
    try:
        msg = hand_command_t.decode(data)
    except (ValueError, struct.error, IndexError, TypeError) as e:
        raise ValueError(f"does not decode as hand_command_t: {e}") from None
    q = [float(x) for x in msg.motor_position]
    if not all(math.isfinite(x) for x in q):
        raise ValueError(f"motor_position = {q}: must be finite")
    f = [float(x) for x in msg.motor_current_factor]
    if not all(math.isfinite(x) for x in f):
        raise ValueError(f"motor_current_factor = {f}: must be finite")
    if any(int(b) not in (0, 1) for b in msg.brake):
        raise ValueError(f"brake = {[int(b) for b in msg.brake]}: each must be 0 or 1")
    return msg


def make_servo_bus(cfg: HardwareConfig) -> ServoBus:
    """A ServoBus for the configured port, IDs, baud, directions, offsets and timeout, reopened
    with the board's back-off."""
    return ServoBus(cfg.dynamixel_port, cfg.servo_ids, cfg.baud_rate, cfg.motor_directions,
                    cfg.motor_zero_offsets, cfg.servo_timeout_ms,
                    reconnect_min=cfg.board_reconnect_min, reconnect_max=cfg.board_reconnect_max)


def make_board_link(cfg: HardwareConfig) -> BoardLink:
    """A BoardLink for the configured port, baud, staleness and back-off."""
    return BoardLink(cfg.board_port, cfg.board_baud, cfg.board_stale_timeout,
                     cfg.board_reconnect_min, cfg.board_reconnect_max)


class HandDriver:
    """Servos + board <-> LCM. Use ``start()`` then ``step()`` repeatedly (or ``run()``)."""

    def __init__(self, config: HardwareConfig, lc: lcm_module.LCM,
                 servo: ServoConfig | None = None,
                 servo_bus: ServoBus | None = None, board_link: BoardLink | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 wall_clock: Callable[[], float] = time.time):
        """`servo`: the scenario's servo section (current limit, motor position limits);
        default `ServoConfig()`, the default scenario's."""
        self.cfg = config.validate()
        self.servo = (servo or ServoConfig()).validate()
        self.lc = lc
        self.servos = servo_bus if servo_bus is not None else make_servo_bus(config)
        self.board = board_link if board_link is not None else make_board_link(config)
        self.clock = clock
        self.wall_clock = wall_clock
        self.motor_lower, self.motor_upper = (float(v) for v in self.servo.position_limits)
        self.safe_brakes = np.asarray(config.safe_brakes, int)
        self._command: _Command | None = None
        self.commands_received = 0
        self.commands_rejected = 0
        self.last_rejection = ""
        self._lock = threading.Lock()  # _command and the counters (receive thread)
        self._receiver: threading.Thread | None = None
        self._servo_good_time = np.full(2, -math.inf)  # clock() of each servo's last good read
        self.safe_state = True
        self._hold = np.zeros(2)  # motor goals held in the safe state, rad
        self._goal = np.zeros(2)
        self._factor = np.ones(2)  # Goal Current / servo.current_limit in effect
        self._factor_written: np.ndarray | None = None  # what the servos last got (None: unknown)
        self._brakes = self.safe_brakes.copy()
        self._motor = dict(position=np.zeros(2), velocity=np.zeros(2), current=np.zeros(2),
                           hardware_error=np.zeros(2, int), ok=np.zeros(2, bool))
        self._joint = np.zeros(6)
        self._last_publish = -math.inf
        self._stop = threading.Event()
        self._subscription = None
        self._torque = [False, False]
        self.status_published = 0
        self.last_status: hand_status_t | None = None

    # --- life cycle -------------------------------------------------------------------------
    def start(self) -> None:
        """Open and configure the servos (raises ServoBusError), open the board (retries later
        if absent), hold the present motor positions with torque on, subscribe to commands."""
        cfg = self.cfg
        self.servos.open()
        self.servos.check()
        self._configure_servos()
        state = self.servos.read_state()
        if not state.ok.all():
            missing = [i for i, ok in zip(self.servos.ids, state.ok) if not ok]
            raise ServoBusError(f"could not read the present position of servo(s) {missing}")
        self._update_motor(state, self.clock())
        self._hold = self._motor["position"].copy()
        self._goal = self._hold.copy()
        self.servos.write_goal_positions(self._goal)
        self._torque = self.servos.set_torque(True)
        self.board.open()
        self._subscription = self.lc.subscribe(cfg.command_channel, self._on_command)

    def start_receiver(self) -> bool:
        """Handle LCM on a thread of its own (python ``lcm.LCM`` only: it needs ``fileno()``),
        so that commands are stamped when they arrive; False if ``lc`` cannot."""
        if self._receiver is not None:
            return True
        if not hasattr(self.lc, "fileno"):
            return False
        self._receiver = threading.Thread(target=self._receive_loop, name="hand-driver-lcm",
                                          daemon=True)
        self._receiver.start()
        return True

    def _receive_loop(self) -> None:
        fd = self.lc.fileno()
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([fd], [], [], 0.05)
                if ready:
                    self.lc.handle_timeout(0)
            except Exception as e:  # a handler error must not end reception
                with self._lock:
                    self.last_rejection = f"LCM receive error: {e}"

    def shutdown(self) -> None:
        """Torque off (best effort), unsubscribe, close the ports."""
        self._stop.set()
        if self._receiver is not None:
            self._receiver.join(timeout=1.0)
            self._receiver = None
        try:
            if self.servos.port is not None:
                self.servos.set_torque(False, raise_on_error=False)
                self._torque = [False, False]
        finally:
            if self._subscription is not None:
                self.lc.unsubscribe(self._subscription)
                self._subscription = None
            self.servos.close()
            self.board.close()

    def stop(self) -> None:
        """Make ``run()`` return (thread-safe)."""
        self._stop.set()

    def run(self, duration: float | None = None) -> None:
        """Step at the status rate until stop(), Ctrl-C or ``duration`` s; then shutdown()."""
        period = 1.0 / self.cfg.status_rate
        self.start_receiver()
        t_end = None if duration is None else self.clock() + duration
        next_t = self.clock()
        try:
            while not self._stop.is_set() and (t_end is None or self.clock() < t_end):
                self.step()
                next_t += period
                if next_t < self.clock():
                    next_t = self.clock()
                delay = self.next_step_time(next_t) - self.clock()
                if delay > 0:
                    self._stop.wait(delay)
        except KeyboardInterrupt:
            pass
        finally:
            self.shutdown()

    def next_step_time(self, periodic: float) -> float:
        """When run() starts the next step: the periodic time, or the moment the command
        expires if that comes first (so the safe state is not entered late)."""
        cmd = self._command
        if cmd is None or self.safe_state:
            return periodic
        return min(periodic, cmd.arrival + self.cfg.command_timeout + 1e-4)

    # --- commands -------------------------------------------------------------------------------
    def _on_command(self, channel: str, data: bytes) -> None:
        """LCM handler: stamp, decode and check a command; refuse (count, reason) anything
        else. Never raises."""
        arrival = self.clock()
        try:
            msg = decode_command(data)
        except Exception as e:  # everything: a message must not stop the driver
            with self._lock:
                self.commands_rejected += 1
                self.last_rejection = f"command refused: {e}"
            return
        q = np.asarray(msg.motor_position, float)
        clamped_q = np.clip(q, self.motor_lower, self.motor_upper)
        f = np.asarray(msg.motor_current_factor, float)
        clamped_f = np.clip(f, 1.0, self.servo.current_boost_max)
        with self._lock:
            self._command = _Command(clamped_q, np.asarray([1 if b else 0 for b in msg.brake]),
                                     clamped_q != q, clamped_f, clamped_f != f,
                                     int(msg.utime), arrival)
            self.commands_received += 1

    # --- one cycle ------------------------------------------------------------------------------
    def step(self) -> hand_status_t | None:
        """One driver cycle. Returns the status message if one was published this step."""
        if self._receiver is None:
            while self.lc.handle_timeout(0) > 0:
                pass
        now = self.clock()
        self._decide(now)
        self._write_goal_currents()
        self.servos.write_goal_positions(self._goal)
        self.board.send_brakes(self._brakes)
        self.board.poll()
        self._update_motor(self.servos.read_state(), self.clock())
        if self.servos.take_reconnected():
            self._restore_servos()
        self._update_joints()
        if self._decide(self.clock()):  # the command expired during the reads
            self._write_goal_currents()
            self.servos.write_goal_positions(self._goal)
            self.board.send_brakes(self._brakes)

        period = 1.0 / self.cfg.status_rate
        if now - self._last_publish >= period - 1e-4:
            # Keep the status schedule's phase when stepped faster than the rate (extra steps
            # at a command's expiry, a caller's own loop); restart it after a gap.
            gap = now - self._last_publish
            self._last_publish = now if gap > 2 * period else self._last_publish + period
            return self.publish_status()
        return None

    def _decide(self, now: float) -> bool:
        """Set goals and brakes from the command or the safe state; True if the safe state
        was entered now."""
        with self._lock:
            cmd = self._command
        fresh_cmd = cmd is not None and now - cmd.arrival <= self.cfg.command_timeout
        if fresh_cmd:
            self.safe_state = False
            self._goal = cmd.motor_position.copy()
            self._factor = cmd.current_factor.copy()
            self._brakes = cmd.brakes.copy()
            return False
        entering = not self.safe_state
        if entering:  # hold where the motors are now
            ok = self._motor["ok"]
            self._hold = np.where(ok, self._motor["position"], self._goal)
        self.safe_state = True
        self._goal = self._hold.copy()
        self._factor = np.ones(2)
        self._brakes = self.safe_brakes.copy()
        return entering

    def _configure_servos(self) -> None:
        """Operating mode, Current Limit (current_limit * current_boost_max), P gain, and the
        nominal Goal Current (factor 1), which `_write_goal_currents` then raises if asked."""
        self.servos.configure(self.servo.current_limit_units, self.cfg.position_p_gain,
                              goal_current=self.servo.goal_current_units(1.0))
        self._factor_written = np.ones(2)

    def _write_goal_currents(self) -> None:
        """Goal Current = factor * servo.current_limit, written when it differs from what the
        servos last got (and again after a failed write)."""
        if self._factor_written is not None and np.array_equal(self._factor, self._factor_written):
            return
        units = [self.servo.goal_current_units(f) for f in self._factor]
        if self.servos.write_goal_currents(units):
            self._factor_written = self._factor.copy()

    def _restore_servos(self) -> None:
        """After a Dynamixel reconnect: if a servo lost its torque (power cycled), configure
        both again and hold their present positions (best effort; retried next reconnect)."""
        try:
            if all(t is True for t in self.servos.read_torque_enabled()):
                return
            self._configure_servos()
            state = self.servos.read_state()
            self._update_motor(state, self.clock())
            self._hold = np.where(state.ok, state.position, self._hold)
            self._goal = self._hold.copy() if self.safe_state else self._goal
            self.servos.write_goal_positions(self._goal)
            self._torque = self.servos.set_torque(True, raise_on_error=False)
        except (ServoBusError, AttributeError, TypeError) as e:
            self.servos.last_error_text = [str(e)] * len(self.servos.ids)

    def _update_motor(self, state, now: float) -> None:
        m = self._motor
        ok = state.ok
        for key in ("position", "velocity", "current", "hardware_error"):
            m[key] = np.where(ok, getattr(state, key), m[key])
        m["ok"] = ok.copy()
        self._servo_good_time = np.where(ok, now, self._servo_good_time)

    def servo_age(self) -> np.ndarray:
        """s since each servo's last accepted reply (inf if none)."""
        return self.clock() - self._servo_good_time

    def servo_fresh(self) -> np.ndarray:
        return self.servo_age() <= self.cfg.servo_stale_timeout

    def _update_joints(self) -> None:
        rep = self.board.latest
        if rep is not None:
            self._joint = counts_to_joint_angles(rep.encoder_counts, self.cfg.encoder_zero_offsets,
                                                 self.cfg.encoder_directions)

    def faults(self) -> list[str]:
        """Human-readable active faults, e.g. 'servo 2 hardware error 0x20 (overload)'."""
        out = []
        m = self._motor
        for i, dxl_id in enumerate(self.servos.ids):
            bits = int(m["hardware_error"][i])
            if bits:
                out.append(f"servo {dxl_id} hardware error 0x{bits:02X} "
                           f"({describe_hardware_error(bits)})")
            if not self.servo_fresh()[i]:
                out.append(f"servo {dxl_id} not responding")
        if not self.board.fresh:
            out.append("board stale" + (f": {self.board.last_error_text}"
                                        if self.board.last_error_text else ""))
        rep = self.board.latest
        if rep is not None and rep.fault_mask:
            out.append(f"board fault mask 0x{rep.fault_mask:02X}")
        return out

    def status_message(self) -> hand_status_t:
        """The current hand_status_t (not published)."""
        msg = hand_status_t()
        msg.utime = int(self.wall_clock() * 1e6)
        rep = self.board.latest
        msg.joint_position = [float(x) for x in self._joint]
        if rep is not None:
            msg.encoder_counts = list(rep.encoder_counts)
            msg.tof_range_mm = list(rep.tof_range_mm)
            msg.tof_status = list(rep.tof_status)
            msg.brake_state = [bool(b) for b in rep.brakes]
        else:
            msg.tof_range_mm = [255] * 8
        m = self._motor
        msg.motor_position = [float(x) for x in m["position"]]
        msg.motor_velocity = [float(x) for x in m["velocity"]]
        msg.motor_current = [float(x) for x in m["current"]]
        msg.motor_hardware_error = [int(x) for x in m["hardware_error"]]
        msg.motor_torque_enabled = [bool(t) and not e for t, e in
                                    zip(self._torque, m["hardware_error"])]
        msg.board_fresh = bool(self.board.fresh)
        age = self.board.age()
        msg.board_age = -1.0 if math.isinf(age) else float(age)
        msg.board_frames_dropped = int(self.board.decoder.frames_dropped)
        msg.board_reports_missed = int(self.board.reports_missed)
        msg.board_reconnects = int(self.board.reconnects)
        msg.servo_fresh = [bool(x) for x in self.servo_fresh()]
        msg.servo_age = [-1.0 if math.isinf(a) else float(a) for a in self.servo_age()]
        msg.servo_comm_errors = [int(x) for x in self.servos.comm_errors]
        bus = self.servos
        msg.servo_replies_dropped = [int(x) for x in getattr(bus, "replies_dropped", [0, 0])]
        msg.servo_foreign_replies = int(getattr(bus, "foreign_replies", 0))
        msg.servo_corrupt_replies = int(getattr(bus, "corrupt_replies", 0))
        msg.servo_bytes_flushed = int(getattr(bus, "bytes_flushed", 0))
        msg.servo_reconnects = int(getattr(bus, "reconnects", 0))
        cmd = self._command
        msg.command_clamped = [bool(x) for x in cmd.clamped] if cmd is not None else [False] * 2
        msg.motor_current_factor = [float(x) for x in self._factor]
        msg.current_factor_clamped = ([bool(x) for x in cmd.factor_clamped] if cmd is not None
                                      else [False] * 2)
        msg.safe_state = bool(self.safe_state)
        msg.last_command_utime = cmd.utime if cmd is not None else 0
        with self._lock:
            msg.commands_received = int(self.commands_received)
            msg.commands_rejected = int(self.commands_rejected)
            msg.last_rejection = self.last_rejection
        msg.fault_text = "; ".join(self.faults())
        return msg

    def publish_status(self) -> hand_status_t:
        msg = self.status_message()
        self.lc.publish(self.cfg.status_channel, msg.encode())
        self.status_published += 1
        self.last_status = msg
        return msg
