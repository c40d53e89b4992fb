"""The hardware hand station: an LCM interface Diagram with the simulated station's `hand.*` ports.

``MakeHardwareInterface(scenario, meshcat=None, lcm=None, hardware_config=None)`` returns a
Diagram named ``hand_station`` (Drake's planar_gripper / manipulation-station pattern):

    LcmPump (handles the DrakeLcm's messages while the Simulator runs; or LcmInterfaceSystem)
    LcmSubscriberSystem(hand_status_t) -> StatusDecoder -> hand.* measured outputs
    hand.* command inputs -> CommandEncoder -> LcmPublisherSystem(hand_command_t, status rate)

Ports (docs/architecture.md): inputs ``hand.motor_position_command`` (2, rad),
``hand.brake_command`` (6, 0/1), ``hand.motor_current_factor`` (2, optional: Goal Current /
servo.current_limit); outputs ``hand.joint_position_measured`` (6, rad),
``hand.tof_range_measured`` (8, mm), ``hand.motor_position_measured`` (2, rad),
``hand.tof_status`` (8) -- exactly as the simulated station -- plus the hardware-only
``HARDWARE_ONLY_PORTS``: ``hand.status_age`` (1, s since the last new status arrived, in
Diagram time; with ``Simulator.set_target_realtime_rate(1.0)`` that is wall time),
``hand.status_stale`` (1: 1 when no status yet or older than ``status_max_age``),
``hand.fault_flags`` (``len(FAULT_FLAGS)``, 0/1 in the order of ``FAULT_FLAGS``) and
``hand.command_held`` (1: the stale rule overrides the command; the reason is on
``hand.fault_flags``). Diagnostics use the ``hw.``
prefix (``hw.brake_state``, ``hw.motor_velocity``, ``hw.motor_current``,
``hw.motor_position_commanded``, ``hw.brake_commanded``, ``hw.status`` (the hand_status_t)).
There are no ``sim.*`` ports and no plant (``StationSimulator`` just advances time).

Stale rule: while any source is stale -- the status itself (older than ``status_max_age``), the
board behind it (``board_fresh`` false) or either servo (``servo_fresh`` false) -- the encoder
sends the last *measured* motor positions (so the motors stop where they were last seen),
engages all six brakes and sets ``hand.command_held``; ``hand.fault_flags`` says which source. Before the
first status ever arrives the motor goals are sent as NaN, which the driver rejects, so it stays
in its own safe state (holding the motors where they are, brakes = safe_brakes).

Sharing one LCM with an in-process driver (tests, memq://): python ``lcm.LCM("memq://")`` and
``DrakeLcm("memq://")`` are separate buses, so run ``HandDriver(cfg, DrakeLcmAdapter(drake_lcm))``
with the same DrakeLcm as the Diagram, and call ``driver.step()`` and ``Simulator.AdvanceTo`` from
one thread (DrakeLcm's HandleSubscriptions is not meant to be called from two threads at once).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    DiagramBuilder,
    EventStatus,
    LeafSystem,
)

from drake_hand.hardware.config import HardwareConfig
from drake_hand.scenario import load_hardware_config
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_command_t, hand_status_t

#: Order of the entries of ``hand.fault_flags``.
FAULT_FLAGS = (
    "status_stale",  # no status yet or the newest is older than status_max_age
    "no_status",  # no status has ever arrived
    "driver_safe_state",  # the driver has no fresh command (it holds motors, safe brakes)
    "board_stale",  # the driver's board reports are stale
    "servo_left_not_responding",
    "servo_right_not_responding",
    "servo_left_hardware_error",
    "servo_right_hardware_error",
    "command_clamped_left",
    "command_clamped_right",
)
#: ``hand.*`` outputs that only the hardware interface has.
HARDWARE_ONLY_PORTS = ("hand.status_age", "hand.status_stale", "hand.fault_flags",
                       "hand.command_held")
#: How often the decoder looks for a new message and the encoder's inputs are sampled, s.
DEFAULT_UPDATE_PERIOD = 0.005


def make_drake_lcm(cfg: HardwareConfig, lcm=None):
    """``lcm`` if given, else a DrakeLcm on ``cfg.lcm_url`` ("" = the LCM default URL)."""
    if lcm is not None:
        return lcm
    from pydrake.lcm import DrakeLcm

    return DrakeLcm(cfg.lcm_url) if cfg.lcm_url else DrakeLcm()


class LcmPump(LeafSystem):
    """Calls ``lcm.HandleSubscriptions(0)`` every ``period`` s from Python.

    Used instead of Drake's ``LcmInterfaceSystem`` by default: that one dispatches from C++
    during ``Simulator.AdvanceTo`` (GIL released), and a *Python* handler subscribed to the same
    DrakeLcm (``DrakeLcm.Subscribe``, e.g. an in-process driver through DrakeLcmAdapter, or a
    test's listener) then runs without the GIL and crashes the process (seen with pydrake 1.58).
    From here the handlers run with the GIL held. The LcmSubscriberSystems notice the handled
    messages at their next update-time check, so the added latency is at most ``period``.
    """

    def __init__(self, lcm, period: float = DEFAULT_UPDATE_PERIOD):
        super().__init__()
        self._lcm = lcm
        self.DeclarePeriodicPublishEvent(period, 0.0, self._pump)
        self.DeclareInitializationPublishEvent(self._pump)

    def _pump(self, context):
        while self._lcm.HandleSubscriptions(0) > 0:
            pass
        return EventStatus.Succeeded()


# ----------------------------------------------------------------------------- decoder
def board_report_time(msg: hand_status_t) -> float:
    """When the driver received the board report that `msg` carries (driver wall clock, s since
    the Unix epoch: the status's utime less its board age; -inf if no report ever arrived). Two
    statuses that carry the same report give it to within the jitter between the driver's clock
    reads (microseconds); successive reports are a ToF period apart."""
    return msg.utime * 1e-6 - msg.board_age if msg.board_age >= 0.0 else -math.inf


@dc.dataclass(frozen=True)
class StatusSnapshot:
    """The last hand_status_t, decoded; never mutated (kept in abstract state)."""

    received: bool = False
    arrival_time: float = -math.inf  # Diagram time, s
    utime: int = 0
    board_report_time: float = -math.inf  # `board_report_time(message)`
    raw: bytes = b""
    joint_position: np.ndarray = dc.field(default_factory=lambda: np.zeros(6))
    tof_range_mm: np.ndarray = dc.field(default_factory=lambda: np.full(8, 255.0))
    tof_status: np.ndarray = dc.field(default_factory=lambda: np.zeros(8))
    motor_position: np.ndarray = dc.field(default_factory=lambda: np.zeros(2))
    motor_velocity: np.ndarray = dc.field(default_factory=lambda: np.zeros(2))
    motor_current: np.ndarray = dc.field(default_factory=lambda: np.zeros(2))
    brake_state: np.ndarray = dc.field(default_factory=lambda: np.ones(6))
    flags: np.ndarray = dc.field(default_factory=lambda: np.zeros(len(FAULT_FLAGS)))
    message: object = None

    @staticmethod
    def from_message(msg: hand_status_t, raw: bytes, t: float) -> "StatusSnapshot":
        f = dict.fromkeys(FAULT_FLAGS, 0.0)
        f["driver_safe_state"] = float(msg.safe_state)
        f["board_stale"] = float(not msg.board_fresh)
        for i, side in enumerate(("left", "right")):
            f[f"servo_{side}_not_responding"] = float(not msg.servo_fresh[i])
            f[f"servo_{side}_hardware_error"] = float(msg.motor_hardware_error[i] != 0)
            f[f"command_clamped_{side}"] = float(msg.command_clamped[i])
        return StatusSnapshot(
            received=True, arrival_time=t, utime=int(msg.utime), raw=raw,
            board_report_time=board_report_time(msg),
            joint_position=np.asarray(msg.joint_position, float),
            tof_range_mm=np.asarray(msg.tof_range_mm, float),
            tof_status=np.asarray(msg.tof_status, float),
            motor_position=np.asarray(msg.motor_position, float),
            motor_velocity=np.asarray(msg.motor_velocity, float),
            motor_current=np.asarray(msg.motor_current, float),
            brake_state=np.asarray([1.0 if b else 0.0 for b in msg.brake_state]),
            flags=np.array([f[k] for k in FAULT_FLAGS]), message=msg)


class StatusDecoder(LeafSystem):
    """hand_status_t (abstract input ``hand_status``) -> the station's measured vectors.

    Every ``update_period`` s it compares the subscriber's message with the one it holds and,
    when it changed, stores the decoded copy and the arrival time (abstract state). Outputs are
    the held values; ``status_age`` = now - arrival (inf before the first message), and
    ``status_stale`` = 1 when no message yet or age > ``max_age``; ``source_stale`` = 1 when
    the status is stale or it says the board or either servo is (the stale rule's input).
    """

    def __init__(self, max_age: float, update_period: float = DEFAULT_UPDATE_PERIOD):
        super().__init__()
        self._max_age = float(max_age)
        self._empty_raw = hand_status_t().encode()
        self.DeclareAbstractInputPort("hand_status", AbstractValue.Make(hand_status_t()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(StatusSnapshot()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(update_period, 0.0, self._update)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)

        def vec(name, n, getter):
            self.DeclareVectorOutputPort(
                name, n, lambda ctx, out: out.SetFromVector(getter(self._snap(ctx))),
                {self.abstract_state_ticket(self._state)})

        vec("joint_position_measured", 6, lambda s: s.joint_position)
        vec("tof_range_measured", 8, lambda s: s.tof_range_mm)
        vec("motor_position_measured", 2, lambda s: s.motor_position)
        vec("tof_status", 8, lambda s: s.tof_status)
        vec("brake_state", 6, lambda s: s.brake_state)
        vec("motor_velocity", 2, lambda s: s.motor_velocity)
        vec("motor_current", 2, lambda s: s.motor_current)
        vec("status_received", 1, lambda s: [float(s.received)])
        vec("board_report_time", 1, lambda s: [s.board_report_time])
        self.DeclareVectorOutputPort("status_age", 1, self._calc_age,
                                     {self.time_ticket(), self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("status_stale", 1, self._calc_stale,
                                     {self.time_ticket(), self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("source_stale", 1, self._calc_source_stale,
                                     {self.time_ticket(), self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("fault_flags", len(FAULT_FLAGS), self._calc_flags,
                                     {self.time_ticket(), self.abstract_state_ticket(self._state)})
        self.DeclareAbstractOutputPort(
            "hand_status", lambda: AbstractValue.Make(hand_status_t()), self._calc_message,
            {self.abstract_state_ticket(self._state)})

    def _snap(self, context) -> StatusSnapshot:
        return context.get_abstract_state(self._state).get_value()

    def _update(self, context, state):
        msg = self.get_input_port(0).Eval(context)
        raw = msg.encode()
        snap = self._snap(context)
        if raw != snap.raw and raw != self._empty_raw:
            state.get_mutable_abstract_state(self._state).set_value(
                StatusSnapshot.from_message(msg, raw, context.get_time()))
        return EventStatus.Succeeded()

    def age(self, context) -> float:
        snap = self._snap(context)
        return context.get_time() - snap.arrival_time if snap.received else math.inf

    def stale(self, context) -> bool:
        return not self.age(context) <= self._max_age

    def _calc_age(self, context, out: BasicVector):
        out.SetFromVector([self.age(context)])

    def _calc_stale(self, context, out: BasicVector):
        out.SetFromVector([float(self.stale(context))])

    def source_stale(self, context) -> bool:
        """The status is stale, or it reports the board or a servo stale."""
        if self.stale(context):
            return True
        f = dict(zip(FAULT_FLAGS, self._snap(context).flags))
        return bool(f["board_stale"] or f["servo_left_not_responding"]
                    or f["servo_right_not_responding"])

    def _calc_source_stale(self, context, out: BasicVector):
        out.SetFromVector([float(self.source_stale(context))])

    def _calc_flags(self, context, out: BasicVector):
        snap = self._snap(context)
        flags = snap.flags.copy()
        flags[0] = float(self.stale(context))
        flags[1] = float(not snap.received)
        out.SetFromVector(flags)

    def _calc_message(self, context, out):
        snap = self._snap(context)
        out.set_value(snap.message if snap.message is not None else hand_status_t())


# ----------------------------------------------------------------------------- encoder
def current_factor_input(port, context) -> np.ndarray:
    """The value (2) of a station's optional `motor_current_factor` input port: 1 where it is
    unconnected or not finite (the nominal servo.current_limit)."""
    if not port.HasValue(context):
        return np.ones(2)
    f = np.asarray(port.Eval(context), float)
    return np.where(np.isfinite(f), f, 1.0)


class CommandEncoder(LeafSystem):
    """hand.* commands -> hand_command_t, with the stale rule.

    Inputs ``motor_position_command`` (2), ``brake_command`` (6), ``source_stale`` (1: the
    status, the board or a servo is stale),
    ``status_received`` (1), ``motor_position_measured`` (2), ``motor_current_factor`` (2,
    optional: 1 when unconnected). Outputs ``hand_command``
    (hand_command_t), ``motor_position_commanded`` (2), ``brake_commanded`` (6),
    ``command_held`` (1). Fresh status: the inputs pass through (non-finite motor goals are
    replaced by the measured positions, non-finite current factors by 1, brakes thresholded
    at 0.5). Stale: motors = last measured positions, all brakes engaged, current factor 1;
    before any status: motors NaN (driver rejects).
    """

    def __init__(self):
        super().__init__()
        self._u = self.DeclareVectorInputPort("motor_position_command", 2)
        self._b = self.DeclareVectorInputPort("brake_command", 6)
        self._stale = self.DeclareVectorInputPort("source_stale", 1)
        self._received = self.DeclareVectorInputPort("status_received", 1)
        self._meas = self.DeclareVectorInputPort("motor_position_measured", 2)
        self._factor = self.DeclareVectorInputPort("motor_current_factor", 2)
        self.DeclareAbstractOutputPort("hand_command", lambda: AbstractValue.Make(hand_command_t()),
                                       self._calc_message)
        self.DeclareVectorOutputPort("motor_position_commanded", 2,
                                     lambda c, o: o.SetFromVector(self.command(c)[0]))
        self.DeclareVectorOutputPort("brake_commanded", 6,
                                     lambda c, o: o.SetFromVector(self.command(c)[1]))
        self.DeclareVectorOutputPort("command_held", 1,
                                     lambda c, o: o.SetFromVector([float(self.command(c)[2])]))

    def command(self, context):
        """(motor goals (2), brakes (6), held: bool)."""
        meas = np.asarray(self._meas.Eval(context), float)
        if self._received.Eval(context)[0] < 0.5:
            return np.full(2, np.nan), np.ones(6), True
        if self._stale.Eval(context)[0] > 0.5:
            return meas.copy(), np.ones(6), True
        u = np.asarray(self._u.Eval(context), float)
        u = np.where(np.isfinite(u), u, meas)
        b = (np.asarray(self._b.Eval(context), float) > 0.5).astype(float)
        return u, b, False

    def current_factor(self, context, held: bool) -> np.ndarray:
        """The Goal Current factor to send (2): the input (`current_factor_input`), or 1 while
        the command is `held`, as `command` says."""
        return np.ones(2) if held else current_factor_input(self._factor, context)

    def _calc_message(self, context, out):
        u, b, held = self.command(context)
        msg = hand_command_t()
        msg.utime = int(time.time() * 1e6)
        msg.motor_position = [float(x) for x in u]
        msg.motor_current_factor = [float(x) for x in self.current_factor(context, held)]
        msg.brake = [bool(x) for x in b]
        out.set_value(msg)


# ----------------------------------------------------------------------------- the Diagram
def MakeHardwareInterface(scenario, meshcat=None, lcm=None,
                          hardware_config: HardwareConfig | None = None,
                          update_period: float = DEFAULT_UPDATE_PERIOD,
                          lcm_pump: str = "python"):
    """The hardware ``hand_station`` Diagram (see the module docstring).

    lcm: a ``DrakeLcm`` (default: one on ``hardware_config.lcm_url``). hardware_config: default
    ``load_hardware_config()`` (diagrams/hardware_config.yaml): channels, status rate (the
    command publish period is 1 / status_rate) and ``status_max_age``. meshcat: draws the hand
    at the measured angles with the measured beams (``MeasuredHandVisualizer``).
    lcm_pump: "python" (``LcmPump``, safe with Python handlers on the same DrakeLcm) or
    "interface" (Drake's ``LcmInterfaceSystem``; only when nothing else in this process
    subscribes to ``lcm`` with a Python handler).
    """
    from pydrake.systems.lcm import (
        LcmInterfaceSystem,
        LcmPublisherSystem,
        LcmSubscriberSystem,
    )

    cfg = (hardware_config or load_hardware_config()).validate()
    lcm = make_drake_lcm(cfg, lcm)
    builder = DiagramBuilder()
    if lcm_pump == "interface":
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
    elif lcm_pump == "python":
        builder.AddNamedSystem("lcm_pump", LcmPump(lcm, update_period))
    else:
        raise ValueError(f"lcm_pump = {lcm_pump!r}: expected 'python' or 'interface'")
    sub = builder.AddNamedSystem("status_subscriber", LcmSubscriberSystem.Make(
        channel=cfg.status_channel, lcm_type=hand_status_t, lcm=lcm))
    dec = builder.AddNamedSystem("status_decoder", StatusDecoder(cfg.status_max_age,
                                                                 update_period))
    builder.Connect(sub.get_output_port(), dec.GetInputPort("hand_status"))
    enc = builder.AddNamedSystem("command_encoder", CommandEncoder())
    for name in ("source_stale", "status_received", "motor_position_measured"):
        builder.Connect(dec.GetOutputPort(name), enc.GetInputPort(name))
    pub = builder.AddNamedSystem("command_publisher", LcmPublisherSystem.Make(
        channel=cfg.command_channel, lcm_type=hand_command_t, lcm=lcm,
        publish_period=1.0 / cfg.status_rate))
    builder.Connect(enc.GetOutputPort("hand_command"), pub.get_input_port())

    builder.ExportInput(enc.GetInputPort("motor_position_command"), "hand.motor_position_command")
    builder.ExportInput(enc.GetInputPort("brake_command"), "hand.brake_command")
    builder.ExportInput(enc.GetInputPort("motor_current_factor"), "hand.motor_current_factor")
    for name in ("joint_position_measured", "tof_range_measured", "motor_position_measured",
                 "tof_status", "status_age", "status_stale", "fault_flags"):
        builder.ExportOutput(dec.GetOutputPort(name), f"hand.{name}")
    builder.ExportOutput(enc.GetOutputPort("command_held"), "hand.command_held")
    for name in ("brake_state", "motor_velocity", "motor_current", "board_report_time"):
        builder.ExportOutput(dec.GetOutputPort(name), f"hw.{name}")
    builder.ExportOutput(dec.GetOutputPort("hand_status"), "hw.status")
    builder.ExportOutput(enc.GetOutputPort("motor_position_commanded"),
                         "hw.motor_position_commanded")
    builder.ExportOutput(enc.GetOutputPort("brake_commanded"), "hw.brake_commanded")

    if meshcat is not None:
        from drake_hand.station.visualization import add_measured_hand_visualization

        add_measured_hand_visualization(builder, dec, scenario, meshcat)

    return builder.Build()


# ----------------------------------------------------------------------------- status checks
def status_state(station, station_context) -> dict:
    """The interface's view of the hardware: age (s), stale, held, faults (list of names),
    the driver's fault_text. ``station_context`` is the station's own context."""
    age = float(station.GetOutputPort("hand.status_age").Eval(station_context)[0])
    stale = bool(station.GetOutputPort("hand.status_stale").Eval(station_context)[0] > 0.5)
    held = bool(station.GetOutputPort("hand.command_held").Eval(station_context)[0] > 0.5)
    flags = station.GetOutputPort("hand.fault_flags").Eval(station_context)
    msg = station.GetOutputPort("hw.status").Eval(station_context)
    return dict(age=age, stale=stale, command_held=held,
                faults=[n for n, f in zip(FAULT_FLAGS, flags) if f > 0.5],
                fault_text=getattr(msg, "fault_text", "") or "")


def describe_status(station, station_context) -> str:
    """One line, e.g. 'status fresh (age 0.012 s)' or 'status STALE (age 0.53 s): motors held,
    all brakes engaged; faults: status_stale, board_stale'."""
    s = status_state(station, station_context)
    age = "never received" if math.isinf(s["age"]) else f"age {s['age']:.3f} s"
    line = f"status {'STALE' if s['stale'] else 'fresh'} ({age})"
    if s["command_held"]:
        line += ": commands held (motors at their last measured positions, all brakes engaged)"
    if s["faults"]:
        line += "; faults: " + ", ".join(s["faults"])
    if s["fault_text"]:
        line += f"; driver: {s['fault_text']}"
    return line


def wait_for_status(lcm, channel: str = "HAND_STATUS", timeout: float = 5.0) -> bool:
    """Blocks until one message arrives on `channel` of the DrakeLcm `lcm` (True) or `timeout`
    s pass (False). A hardware run waits for the driver before it starts its clock (the
    controller's approach, a calibration sweep are timed from t = 0)."""
    got = [False]  # DrakeLcm cannot unsubscribe: the handler only sets a flag
    lcm.Subscribe(channel, lambda data: got.__setitem__(0, True))
    end = time.monotonic() + timeout
    while not got[0] and time.monotonic() < end:
        lcm.HandleSubscriptions(50)
    return got[0]
