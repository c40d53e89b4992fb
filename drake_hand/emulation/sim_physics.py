"""The emulated hardware driven by the simulated station's physics.

``SimulatedHandPhysics(scenario, hardware_config)`` owns a simulated station
(``MakeHandStation(scenario)``) and a ``StationSimulator`` that a background thread advances in
(scaled) real time. ``attach(emulated_hand)`` installs its two callbacks:

- servo physics (servo emulator thread, every ~5 ms): the emulated servos' goal positions
  (servo shaft rad) become the station's ``hand.motor_position_command`` through the configured
  motor directions / zero offsets (``motor = dir * (servo - zero)``, as the driver's ServoBus);
  torque off => the spool target follows the spool (no drive, reported current 0); the servo's
  current limit (min of the control table's Current Limit and Goal Current, and of the station's
  actuator limit current_limit * current_boost_max) becomes the station's
  ``hand.motor_current_factor`` (I_lim / current_limit), which limits the PD target as the
  station's command limiter does. Returns the simulated spool positions / velocities and the
  PD current, in servo units.
- board physics (board emulator thread, 30 Hz): the emulated board's brake states become the
  station's ``hand.brake_command``; returns encoder counts from the true simulated joint angles
  plus the scenario's ``encoders.offset_deg`` (``angles_to_counts`` with the config's zero
  offsets / directions, i.e. the inverse of the
  driver's conversion), and the ToF ranges / status of ``hand.tof_range_measured`` /
  ``hand.tof_status`` (clipped to 0..255 mm).

The callbacks only exchange values under a lock; the simulation runs in its own thread.
"""

from __future__ import annotations

import threading
import time
from collections import deque

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hand.emulation.board_emulator import BoardSample, angles_to_counts
from drake_hand.emulation.servo_emulator import ServoPhysicsOutput
from drake_hand.hand.plant import JOINT_NAMES, MOTOR_NAMES
from drake_hand.sensing.encoders import joint_encoder_offsets
from drake_hand.hardware.config import HardwareConfig
from drake_hand.station.brakes import StationSimulator
from drake_hand.scheduling import lower_thread_priority
from drake_hand.station.station import MakeHandStation, add_constant_commands


class SimulatedHandPhysics:
    """A simulated station in a background thread, exposed as emulator physics callbacks."""

    def __init__(self, scenario, hardware_config: HardwareConfig | None = None, meshcat=None,
                 realtime_rate: float = 1.0, max_chunk: float = 0.05,
                 nice: int = 0):
        """nice: the nice increment of the background thread that `start()` makes
        (`drake_hand.scheduling`: the world yields the cores to the controller's helpers)."""
        self.scenario = scenario
        self.nice = int(nice)
        self.cfg = (hardware_config or HardwareConfig()).validate()
        self.realtime_rate = float(realtime_rate)
        self.max_chunk = float(max_chunk)
        b = DiagramBuilder()
        self.station = b.AddSystem(MakeHandStation(scenario, meshcat=meshcat))
        self._motor_src, self._brake_src = add_constant_commands(b, self.station)
        self._factor_src = b.AddNamedSystem("current_factor_source",
                                            ConstantVectorSource(np.ones(2)))
        b.Connect(self._factor_src.get_output_port(),
                  self.station.GetInputPort("hand.motor_current_factor"))
        self.diagram = b.Build()
        self.sim = StationSimulator(self.diagram, scenario)
        self.sim.initialize()
        self.plant = self.sim.plant
        # The scenario's encoder zero errors, as the simulated station's encoders read them.
        self._encoder_offset = joint_encoder_offsets(scenario.encoders)
        self._object_port = self.station.GetOutputPort("sim.object_pose")
        self._joints = [self.plant.GetJointByName(n) for n in JOINT_NAMES]
        self._motors = [self.plant.GetJointByName(n) for n in MOTOR_NAMES]
        self._dir = np.asarray(self.cfg.motor_directions, float)
        self._zero = np.asarray(self.cfg.motor_zero_offsets, float)
        sv = scenario.servo
        self._kp, self._kd, self._kt = sv.kp, sv.kd, sv.torque_constant
        self._lo, self._hi = sv.position_limits
        self._nominal_amps = sv.current_limit  # A, factor 1
        self._scenario_limit = sv.current_limit * sv.current_boost_max  # A (effort limit / Kt)
        self._lock = threading.Lock()
        self._motor_cmd = np.zeros(2)  # station motor frame, rad
        self._brakes = np.ones(6)
        self._torque = np.zeros(2, bool)
        self._limit_amps = np.full(2, sv.current_limit)
        # (sim s, x m, y m) per brake-update step, the last minute's at most (nobody drains it
        # in `drake-hand emulate`)
        self._object_path: deque[tuple[float, float, float]] = deque(maxlen=6000)
        self._read_outputs()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        self.realtime_lag = 0.0  # s of simulated time behind the scaled wall clock (last check)

    # --- life cycle ---------------------------------------------------------------------------
    def attach(self, hand) -> "SimulatedHandPhysics":
        """Installs the callbacks on an EmulatedHand (``connect_physics``)."""
        hand.connect_physics(self.servo_physics, self.board_physics)
        return self

    def start(self) -> "SimulatedHandPhysics":
        """Runs ``run()`` in a background thread. Not with a Meshcat: Drake's Meshcat must be
        used from the thread that created it, so then call ``run()`` from that thread."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run_in_background, name="sim-physics",
                                        daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Makes ``run()`` return; joins the background thread if ``start()`` made one."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    @property
    def time(self) -> float:
        return self.sim.context.get_time()

    # --- simulation loop ----------------------------------------------------------------------
    def _run_in_background(self) -> None:
        lower_thread_priority(self.nice)
        self.run()

    def run(self, duration: float | None = None) -> None:
        """Advances the station in (scaled) real time until ``stop()`` or ``duration`` wall s.
        An exception inside the simulation is kept in ``error`` (and ends the loop)."""
        wall0, sim0 = time.monotonic(), self.time
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                if duration is not None and now - wall0 >= duration:
                    break
                target = sim0 + (now - wall0) * self.realtime_rate
                t = self.time
                if target - t < self.sim.period:
                    time.sleep(min(0.005, self.sim.period / max(self.realtime_rate, 1e-6)))
                    continue
                self._apply_inputs()
                self._advance(min(target, t + self.max_chunk))
                self._read_outputs()
                self.realtime_lag = max(0.0, target - self.time)
        except Exception as e:  # surfaced through .error; the emulators keep the last values
            self.error = e

    def step(self, dt: float) -> None:
        """Advance ``dt`` s synchronously (when no thread runs; tests)."""
        self._apply_inputs()
        self._advance(self.time + dt)
        self._read_outputs()

    def _apply_inputs(self) -> None:
        ctx = self.sim.context
        with self._lock:
            motor, brakes = self._motor_cmd.copy(), self._brakes.copy()
            torque, limit = self._torque.copy(), self._limit_amps.copy()
        theta = self._theta_now()
        # torque off: no drive, the target follows the spool. The station limits the PD
        # target to the servo's current (its motor_current_factor input).
        target = np.where(torque, motor, theta)
        self._motor_src.get_mutable_source_value(
            self._motor_src.GetMyMutableContextFromRoot(ctx)).SetFromVector(target)
        self._factor_src.get_mutable_source_value(
            self._factor_src.GetMyMutableContextFromRoot(ctx)).SetFromVector(
                limit / self._nominal_amps)
        self._brake_src.get_mutable_source_value(
            self._brake_src.GetMyMutableContextFromRoot(ctx)).SetFromVector(brakes)
        with self._lock:
            self._target = target

    def _theta_now(self) -> np.ndarray:
        pc = self.sim.plant_context()
        return np.array([j.get_angle(pc) for j in self._motors])

    def _advance(self, t: float) -> None:
        # the motor target (torque / current limit) is refreshed every brake-update step, and
        # the object's ground truth recorded there for `drain_object_path`
        def each_step(t_step: float) -> None:
            self._apply_inputs()
            xy = self._object_port.Eval(self.sim.station_context())[:2]
            with self._lock:
                self._object_path.append((t_step, float(xy[0]), float(xy[1])))

        self.sim.advance_to(t, callback=each_step)

    def _read_outputs(self) -> None:
        pc = self.sim.plant_context()
        sc = self.sim.station_context()
        q = np.array([j.get_angle(pc) for j in self._joints])
        theta = np.array([j.get_angle(pc) for j in self._motors])
        omega = np.array([j.get_angular_rate(pc) for j in self._motors])
        tof = np.asarray(self.station.GetOutputPort("hand.tof_range_measured").Eval(sc), float)
        status = np.asarray(self.station.GetOutputPort("hand.tof_status").Eval(sc), float)
        obj = np.asarray(self.station.GetOutputPort("sim.object_pose").Eval(sc), float)
        with self._lock:
            target = getattr(self, "_target", theta)
            torque = self._torque.copy()
            limit = self._limit_amps * self._kt
        tau = np.clip(self._kp * (np.clip(target, self._lo, self._hi) - theta) - self._kd * omega,
                      -limit, limit)
        current = np.where(torque, tau / self._kt, 0.0)
        with self._lock:
            self._q, self._theta, self._omega, self._current = q, theta, omega, current
            self._tof = np.clip(np.nan_to_num(tof, nan=255.0), 0, 255)
            self._tof_status = status
            self._object = obj

    # --- callbacks (emulator threads) ---------------------------------------------------------
    def servo_physics(self, inputs) -> list[ServoPhysicsOutput]:
        """Servo emulator hook: goals in (servo rad), simulated spool state out."""
        inputs = list(inputs)[:2]
        goal = np.array([s.goal_position for s in inputs])
        with self._lock:
            self._motor_cmd = self._dir * (goal - self._zero)
            self._torque = np.array([bool(s.torque_enabled) for s in inputs])
            self._limit_amps = np.minimum([s.current_limit for s in inputs],
                                          self._scenario_limit)
            theta, omega, cur = self._theta.copy(), self._omega.copy(), self._current.copy()
        servo_pos = self._dir * theta + self._zero
        return [ServoPhysicsOutput(float(p), float(d * w), float(d * c))
                for p, w, c, d in zip(servo_pos, omega, cur, self._dir)]

    def board_physics(self, t: float, brakes) -> BoardSample:
        """Board emulator hook: brake states in, encoder counts and ToF out."""
        with self._lock:
            self._brakes = np.asarray(brakes, float)
            q, tof, status = self._q.copy(), self._tof.copy(), self._tof_status.copy()
        return BoardSample(
            encoder_counts=angles_to_counts(q + self._encoder_offset,
                                            self.cfg.encoder_zero_offsets,
                                            self.cfg.encoder_directions),
            tof_range_mm=tuple(int(round(r)) for r in tof),
            tof_status=tuple(int(s) & 0xFF for s in status))

    # --- inspection ---------------------------------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        with self._lock:
            return self._q.copy()

    def motor_angles(self) -> np.ndarray:
        with self._lock:
            return self._theta.copy()

    def brakes(self) -> np.ndarray:
        with self._lock:
            return self._brakes.copy()

    def object_pose(self) -> np.ndarray:
        """[x, y, theta] of the simulated object (ground truth, as of the last step)."""
        with self._lock:
            return self._object.copy()

    def drain_object_path(self) -> np.ndarray:
        """The object's ground truth at every brake-update step (`plant.brake_update_period`,
        10 ms) since the last call (at most the last 60 s), as rows (simulated s, x m, y m);
        empty (0, 3) if none. A success test that reads only `object_pose` at its own rate
        could miss an object passing through the goal between two reads."""
        with self._lock:
            path = list(self._object_path)
            self._object_path.clear()
        return np.asarray(path, float).reshape(-1, 3)
