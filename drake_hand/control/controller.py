"""`HybridMPPIController`: the paper's task controller (approach, then hybrid MPPI) as a LeafSystem.

Inputs:  joint_position_measured (6, rad), motor_position_measured (2, rad),
         object_pose_estimated (3: x, y, theta).
Outputs: motor_position_command (2, rad), brake_command (6, 0/1), motor_current_factor (2:
         the servos' Goal Current / servo.current_limit, 1 unless controller.push_boost raises
         it), diagnostics (abstract, `ControllerDiagnostics`), predicted_object_displacement
         (2, m).

Phases (`ControllerDiagnostics.phase`):
  0 APPROACH: from all joints at zero, follow approach_sequence(preset_grasp(initial pose)),
    one joint per finger per stage, on the path `controller.approach_path` (after 0.2 s; each
    stage lasts its motor move at the servos' profile velocity plus `stage_settle`; the timing
    of station/scripted.py).
  1 CLOSE: with the last stage's joints free, wind each finger's spool at controller.close_rate
    until its pad touches the object (kinematic check: measured joints + estimated object pose,
    pad_gaps), at most `close_timeout` s. With controller.close_contact_tension > 0 a finger
    also stops once its tendon tension, read from the servo's position lag, has risen by that
    much since the close began (`ControllerDiagnostics.close_load_stops` counts the fingers it
    stopped).
  2 MPPI: hybrid MPPI at controller.rate_hz; the time of the switch (first contact) is
    `ControllerDiagnostics.t_contact` (-1 before).

Every decision is a periodic unrestricted update at controller.rate_hz; ALL mutable controller
state (phase, nominal sequences, current configuration, the executing plan, RNG counter, ...) is
one abstract-state `ControllerState`. The only thing on `self` is the rollout engine
(RolloutEngine: the rollout Diagram and its per-configuration contexts) and immutable
configuration.

The MPPI horizon step is controller.horizon_step (0.1 s by default), shorter than the control
period (0.2 s): over one period the motor command follows the chosen plan's first
period/horizon_step steps (a zero-order hold on each), and the warm start shifts every
configuration's sequence by that many steps (with horizon_step = period this is the paper's
"execute the first action, shift by one").

Latency (controller.latency): with "next_period" (the default) the plan an MPPI decision at t
computes from the measurements at t is held in the state as pending and takes effect at the
next decision, t + period, as on the hand, where a decision takes up to one period of wall time
and its command can only be sent after it; during [t, t + period) the previous decision's plan
runs. Samples are rate-limited from the end of the plan that will precede them; with
controller.latency_compensation the rollouts also start from the state the rollout model
predicts for t + period (that plan run for one period from the estimate). With "instant"
the plan takes effect at t (a decision taking no time; the paper's simulation). The approach
and close phases (scripted, a few ms) are never delayed. `predicted_object_displacement` and the
stall rule refer to the plan executing over the coming period.

Where a decision runs (the constructor's `decisions`, a property of the run, not of the
scenario):
  "inline"      inside the periodic update: simulated time waits for it (simulated trials).
  "concurrent"  in the controller's worker thread while the Diagram advances; the next update
                waits for it if it is not done. Results are those of "inline" with next_period
                latency, sample for sample; only wall time differs.
  "realtime"    as "concurrent", but an update never waits (the real hand, `trial --realtime`):
                a decision not done at a period boundary is late, the running plan holds its last
                command, and the decision takes effect at the first boundary after it is done,
                where the next one starts (`ControllerDiagnostics.late_periods` counts them).
                Its decisions are anytime (controller.realtime_deadline): they roll out no
                further batch of samples that would end after that fraction of the period
                (`ControllerDiagnostics.cut_decisions`, `samples_used`).
In the background modes the decision in flight is a handle in the ControllerState (the Context),
the rollouts run in helper processes only (`RolloutEngine(local=False)`), and a decision sees
only what it was given when it started (measurements, nominals, RNG counter).
"""

from __future__ import annotations

import dataclasses as dc
import time
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_hand.control.mppi import HybridMPPI, MPPIParams, shift
from drake_hand.control.rollout import (BRAKE_CONFIGS, CONTACT_TOLERANCE, NUM_CONFIGS,
                                        RolloutEngine)
from drake_hand.hand.grasp import (
    approach_sequence,
    motor_angles_for,
    preset_grasp,
    stage_durations,
)
from drake_hand.hand.kinematics import FingertipKinematics, pad_gaps
from drake_hand.scenario import Scenario

PHASE_APPROACH, PHASE_CLOSE, PHASE_MPPI = 0, 1, 2


@dc.dataclass(frozen=True)
class ControllerDiagnostics:
    """What the controller reports on its `diagnostics` output (one abstract value)."""

    phase: int = PHASE_APPROACH  # PHASE_APPROACH, PHASE_CLOSE or PHASE_MPPI
    config: int = -1  # the executing brake configuration (BRAKE_CONFIGS index), -1 before MPPI
    config_costs: tuple = (np.nan,) * NUM_CONFIGS  # the last decision's cost per configuration
    decision_ms: float = 0.0  # wall time of the last MPPI decision, ms
    t_contact: float = -1.0  # s, when MPPI took over (first contact); -1 before
    goal_distance: float = np.nan  # m, from the estimated object position to the goal
    stalled: int = 0  # the stall rule's count (controller.stall_decisions)
    late_periods: int = 0  # "realtime" decisions: period boundaries at which one was not done
    decisions: int = 0  # MPPI decisions made
    cut_decisions: int = 0  # of them, cut short by controller.realtime_deadline
    samples_used: int = 0  # samples the last decision rolled out
    samples_used_min: int = 0  # the fewest of any decision (0 before the first)
    samples_used_total: int = 0  # summed over the decisions
    damping_scale: float = 1.0  # the rollouts' planar damping factor now (1: the model's)
    damping_scale_max: float = 1.0  # the largest it has been
    current_factor: float = 1.0  # the Goal Current / servo.current_limit now (push_boost)
    boosted_decisions: int = 0  # MPPI decisions made with the current raised
    close_load_stops: int = 0  # fingers the close phase stopped on their tendon tension


DECISION_MODES = ("inline", "concurrent", "realtime")


@dc.dataclass(frozen=True)
class _DecisionInput:
    """What one MPPI decision starts from (taken at its update; the decision reads nothing
    else)."""

    x0: np.ndarray  # rollout start state
    obj_xy: np.ndarray  # object (x, y) in x0, m: the estimate at the update, or (with
    # controller.latency_compensation) the model's prediction for when the plan takes effect
    nominals: np.ndarray  # (K, T, 2) warm start, clipped to the anti-windup band
    config: int  # the current configuration (for the switching rule)
    rng_counter: int
    start: np.ndarray  # (2,) command the new plan follows on
    set_aside: bool  # the stall rule sets the current configuration aside
    damping_scale: float  # the rollouts' planar damping factor (rollout_damping_growth)


@dc.dataclass(frozen=True)
class _Decision:
    """One MPPI decision's outcome."""

    plan: np.ndarray  # (steps per period, 2) motor commands
    brakes: np.ndarray  # (6,)
    config: int
    nominals: np.ndarray  # the shifted warm start for the next decision
    dxy: np.ndarray  # (2,) predicted object displacement over the plan's period, m
    config_costs: tuple
    decision_ms: float  # wall time of the decision
    samples_used: int  # samples rolled out
    cut: bool  # the deadline left samples out


class _InFlight:
    """The handle of a decision running in the controller's worker thread. Copies of the
    ControllerState (Context clones) share the one decision."""

    def __init__(self, future: Future):
        self.future = future

    def __deepcopy__(self, memo):
        return self


@dc.dataclass
class ControllerState:
    phase: int = PHASE_APPROACH
    t_plan: float = 0.0  # time at which `plan` starts
    plan: np.ndarray = dc.field(default_factory=lambda: np.zeros((1, 2)))  # (n, 2) motor cmds
    brakes: np.ndarray = dc.field(default_factory=lambda: np.ones(6))
    nominals: np.ndarray | None = None  # (K, T, 2)
    config: int = -1
    rng_counter: int = 0
    close_motor: np.ndarray = dc.field(default_factory=lambda: np.zeros(2))
    t_close: float = -1.0
    close_lag0: np.ndarray | None = None  # rad, each servo's position lag when the close began
    close_loaded: np.ndarray = dc.field(default_factory=lambda: np.zeros(2, bool))
    t_contact: float = -1.0
    predicted_dxy: np.ndarray = dc.field(default_factory=lambda: np.zeros(2))
    last_obj_xy: np.ndarray | None = None  # estimated object (x, y) at the last decision
    stalled: int = 0  # decisions in a row whose plan fell short of its predicted progress
    damping_scale: float = 1.0  # the rollouts' planar damping factor (rollout_damping_growth)
    damping_scale_max: float = 1.0  # the largest it has been
    push_short: int = 0  # decisions in a row that fell short, for controller.push_boost
    current_factor: float = 1.0  # the Goal Current / servo.current_limit (push_boost)
    boosted_decisions: int = 0  # MPPI decisions made with the current raised
    config_costs: tuple = (np.nan,) * NUM_CONFIGS
    decision_ms: float = 0.0
    goal_distance: float = np.nan  # m, estimated, at the last update
    # latency "next_period": the last decision's plan, brakes and predicted displacement,
    # waiting to take effect at the next decision (None: nothing pending)
    pending_plan: np.ndarray | None = None
    pending_brakes: np.ndarray | None = None
    pending_dxy: np.ndarray | None = None
    in_flight: _InFlight | None = None  # background modes: the running decision
    late_periods: int = 0
    decisions: int = 0
    cut_decisions: int = 0
    samples_used: int = 0
    samples_used_min: int = 0
    samples_used_total: int = 0


class HybridMPPIController(LeafSystem):
    """See the module docstring. `HybridMPPIController(scenario)` builds its own rollout pool
    (controller.rollout_processes processes of controller.workers threads); pass `rollouts=` to
    share one, `workers=` to override, `skip_approach=True` to start in the MPPI phase (tests,
    mid-task starts), `decisions=` ("inline", "concurrent", "realtime") for where decisions
    run."""

    def __init__(self, scenario: Scenario, rollouts: RolloutEngine | None = None,
                 workers: int | None = None, skip_approach: bool = False,
                 stage_settle: float = 0.4,
                 close_timeout: float = 3.0,
                 contact_tolerance: float = CONTACT_TOLERANCE, decisions: str = "inline"):
        super().__init__()
        self._scenario = scenario
        c = scenario.controller
        if decisions not in DECISION_MODES:
            raise ValueError(f"decisions must be one of {DECISION_MODES}, got {decisions!r}")
        if decisions != "inline" and c.latency != "next_period":
            raise ValueError(f"decisions={decisions!r} needs controller.latency next_period "
                             f"(a background decision cannot take effect at its own instant), "
                             f"got {c.latency!r}")
        self._decisions = decisions
        self._period = 1.0 / c.rate_hz
        # Inline decisions use the engine's default split (helpers only, unless there is one
        # process); background decisions never roll out in this process (the GIL).
        self._rollouts = rollouts or RolloutEngine(
            scenario, workers=workers, local=None if decisions == "inline" else False)
        self._worker = (ThreadPoolExecutor(max_workers=1, thread_name_prefix="mppi")
                        if decisions != "inline" else None)
        self._delayed = c.latency == "next_period"
        self._compensate = c.latency_compensation
        self._params = MPPIParams.from_scenario(scenario)
        # Anytime decisions on the wall clock only: a simulated trial's results never depend
        # on the machine's speed.
        self._deadline_s = (c.realtime_deadline / c.rate_hz
                            if decisions == "realtime" and c.realtime_deadline > 0 else None)
        self._chunks = c.realtime_chunks
        self._mppi = HybridMPPI(self._params, scenario.object.goal_xy)
        self._step = c.horizon_step  # s, one horizon step
        self._steps_per_period = max(1, int(round(self._period / self._step)))
        self._seed = c.seed
        self._kin = FingertipKinematics.make(scenario)
        q_grasp = preset_grasp(scenario, kin=self._kin)
        self._approach = approach_sequence(scenario, q_grasp)
        durations = stage_durations(scenario, self._approach, settle=stage_settle)
        self._stage_starts = 0.2 + np.concatenate([[0.0], np.cumsum(durations)])
        self._close_rate = c.close_rate  # rad/s of the spool
        self._close_timeout = close_timeout
        self._tol = contact_tolerance
        self._lo, self._hi = scenario.servo.position_limits
        self._skip_approach = skip_approach
        servo = scenario.servo
        self._windup = 1.0 * servo.current_limit * servo.torque_constant / servo.kp  # rad
        # The servo's position lag (rad) at which the tendon tension has risen by
        # close_contact_tension (inf: off).
        self._close_lag_rise = (c.close_contact_tension * scenario.tendon.spool_radius / servo.kp
                                if c.close_contact_tension > 0 else np.inf)
        self._slack_margin = c.slack_margin  # rad of the motor

        self._q_in = self.DeclareVectorInputPort("joint_position_measured", 6)
        self._m_in = self.DeclareVectorInputPort("motor_position_measured", 2)
        self._o_in = self.DeclareVectorInputPort("object_pose_estimated", 3)
        init = ControllerState(phase=PHASE_MPPI if skip_approach else PHASE_APPROACH)
        self._state = self.DeclareAbstractState(AbstractValue.Make(init))
        self.DeclareVectorOutputPort("motor_position_command", 2, self._calc_motor,
                                     {self.time_ticket(), self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("brake_command", 6, self._calc_brakes,
                                     {self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("motor_current_factor", 2, self._calc_current,
                                     {self.abstract_state_ticket(self._state)})
        self.DeclareAbstractOutputPort("diagnostics",
                                       lambda: AbstractValue.Make(ControllerDiagnostics()),
                                       self._calc_diag, {self.abstract_state_ticket(self._state)})
        self.DeclareVectorOutputPort("predicted_object_displacement", 2, self._calc_pred,
                                     {self.abstract_state_ticket(self._state)})
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)

    # ------------------------------------------------------------------ accessors
    @property
    def rollouts(self) -> RolloutEngine:
        return self._rollouts

    def close(self) -> None:
        """Waits for a decision in flight, then stops the worker thread and the rollout
        helper processes (the Diagram may outlive a trial)."""
        if self._worker is not None:
            self._worker.shutdown(wait=True)
        self._rollouts.close()

    def get_state(self, context) -> ControllerState:
        return context.get_abstract_state(self._state).get_value()

    # ------------------------------------------------------------------ outputs
    def _calc_motor(self, context, out: BasicVector):
        s = self.get_state(context)
        k = int(np.floor((context.get_time() - s.t_plan) / self._step + 1e-9))
        k = min(max(k, 0), len(s.plan) - 1)
        out.SetFromVector(s.plan[k])

    def _calc_brakes(self, context, out):
        out.SetFromVector(self.get_state(context).brakes)

    def _calc_current(self, context, out):
        out.SetFromVector(np.full(2, self.get_state(context).current_factor))

    def _calc_diag(self, context, out):
        s = self.get_state(context)
        out.set_value(ControllerDiagnostics(
            phase=s.phase, config=s.config, config_costs=s.config_costs,
            decision_ms=s.decision_ms, t_contact=s.t_contact, goal_distance=s.goal_distance,
            stalled=s.stalled, late_periods=s.late_periods, decisions=s.decisions,
            cut_decisions=s.cut_decisions, samples_used=s.samples_used,
            samples_used_min=s.samples_used_min, samples_used_total=s.samples_used_total,
            damping_scale=s.damping_scale, damping_scale_max=s.damping_scale_max,
            current_factor=s.current_factor, boosted_decisions=s.boosted_decisions,
            close_load_stops=int(np.sum(s.close_loaded))))

    def _calc_pred(self, context, out):
        out.SetFromVector(self.get_state(context).predicted_dxy)

    # ------------------------------------------------------------------ update
    def _update(self, context, state):
        old = self.get_state(context)
        s = dc.replace(old)
        t = context.get_time()
        q = np.array(self._q_in.Eval(context))
        m = np.array(self._m_in.Eval(context))
        obj = np.array(self._o_in.Eval(context))
        if s.phase == PHASE_APPROACH:
            self._approach_step(s, t)
        if s.phase == PHASE_CLOSE:
            self._close_step(s, t, q, m, obj)
        if s.phase == PHASE_MPPI:
            self._mppi_step(s, t, q, m, obj)
        s.goal_distance = float(np.linalg.norm(obj[:2] - self._mppi.goal))
        state.get_mutable_abstract_state(self._state).set_value(s)
        return EventStatus.Succeeded()

    def _approach_step(self, s: ControllerState, t: float) -> None:
        """The joint position controller of the approach: stage k frees one joint per finger
        and commands the motor angles that bring it to its preset-grasp angle (the servos'
        profile velocity ramps them); each stage lasts its move time plus a settling time."""
        k = int(np.searchsorted(self._stage_starts, t + 1e-9, side="right")) - 1
        if k >= len(self._approach):
            s.phase = PHASE_CLOSE
            s.t_close = t
            s.close_motor = self._approach[-1][0].copy()
            return
        if k < 0:
            s.plan, s.brakes = np.zeros((1, 2)), np.ones(6)
        else:
            target, brakes = self._approach[k]
            s.plan, s.brakes = np.asarray(target, float)[None, :].copy(), brakes.copy()
        s.t_plan = t

    def _close_step(self, s: ControllerState, t, q, m, obj) -> None:
        gaps = pad_gaps(self._kin.pad_centers(q), np.asarray(obj[:2]), obj[2],
                        self._scenario.object.shape)
        # The plan's last command began one horizon step ago, so the servo's profile has
        # reached it and the lag is the spool's load over its position gain.
        lag = s.close_motor - m
        if s.close_lag0 is None:
            s.close_lag0 = lag.copy()
        s.close_loaded = s.close_loaded | (lag - s.close_lag0 > self._close_lag_rise)
        touching = (gaps <= self._tol) | s.close_loaded
        if touching.all() or t - s.t_close >= self._close_timeout:
            s.phase = PHASE_MPPI
            s.t_contact = t
            return
        s.brakes = self._approach[-1][1].copy()
        n = self._steps_per_period
        dm = self._close_rate * self._step * np.arange(1, n + 1)[:, None] * (~touching)[None, :]
        plan = np.clip(s.close_motor[None, :] + dm, self._lo, self._hi)
        s.close_motor = plan[-1].copy()
        s.plan, s.t_plan = plan, t

    def _mppi_step(self, s: ControllerState, t, q, m, obj) -> None:
        if s.t_contact < 0:
            s.t_contact = t
        if self._decisions == "inline":
            inputs = self._decision_input(s, q, m, obj, self._update_stall(s, obj[:2]))
            s.t_plan = t
            self._take(s, self._decide(inputs))
            return
        if s.in_flight is not None and self._decisions == "realtime" \
                and not s.in_flight.future.done():
            s.late_periods += 1  # the running plan holds its last command
            return
        set_aside = self._update_stall(s, obj[:2])  # judges the plan that ran until now
        if s.in_flight is not None:
            self._apply(s, s.in_flight.future.result())  # re-raises the decision's exception
            s.in_flight = None
        else:  # the first decision: hold the last command until its plan takes effect
            self._hold_last_command(s)
        s.t_plan = t
        inputs = self._decision_input(s, q, m, obj, set_aside)
        s.in_flight = _InFlight(self._worker.submit(self._decide, inputs))

    def _decision_input(self, s: ControllerState, q, m, obj, set_aside: bool) -> _DecisionInput:
        """Everything a decision starts from (the RNG counter advances)."""
        if s.nominals is None:
            # Hold the last command (or the measured motors) in every configuration.
            start = s.plan[-1] if s.plan.shape[0] > 0 and np.any(s.plan) else m
            s.nominals = self._mppi.initial_nominals(start)
        # Anti-windup: a goal more than effort_limit / kp ahead of the spool gives the same
        # (saturated) tendon tension as one just that far ahead, so nominals beyond it only
        # hide the actions that would relax the squeeze. Keep them within reach (of the
        # current in effect: a raised Goal Current, controller.push_boost, reaches farther).
        # Likewise a goal far below the taut-tendon angle only leaves slack that must be wound
        # back before the finger can push again (a slack finger is held by friction on the
        # object, not by its spring): keep nominals within `slack_margin` of taut.
        hi = m + self._windup * s.current_factor
        lo = np.minimum(motor_angles_for(self._scenario, q) - self._slack_margin, hi)
        s.nominals = np.clip(s.nominals, lo[None, None, :], hi[None, None, :])
        counter = s.rng_counter
        s.rng_counter += 1
        # The command the new plan follows on: the end of the plan that runs before it.
        before = s.pending_plan if (self._delayed and s.pending_plan is not None) else s.plan
        start = np.clip(before[-1] if before.shape[0] > 0 else m, lo, hi)
        x0 = self._rollouts.start_state(q, m, obj)
        obj_xy = np.asarray(obj[:2], float).copy()
        if self._compensate and s.config >= 0:
            # `before` runs in the current configuration from now until the new plan takes
            # effect, one period on: start the new plan's rollouts where the model puts it.
            x0 = self._rollouts.advance(x0, s.config, before[:self._steps_per_period],
                                        s.damping_scale)
            obj_xy = self._rollouts.object_pose_from_states(x0[:, None])[0][0]
        return _DecisionInput(x0=x0, obj_xy=obj_xy,
                              nominals=s.nominals.copy(), config=s.config, rng_counter=counter,
                              start=start, set_aside=set_aside, damping_scale=s.damping_scale)

    def _decide(self, d: _DecisionInput) -> _Decision:
        """One hybrid-MPPI decision from `d` (no controller state is read or written)."""
        t0 = time.perf_counter()
        rng = np.random.default_rng([self._seed, d.rng_counter])
        deadline = None if self._deadline_s is None else t0 + self._deadline_s
        res = self._mppi.plan(d.nominals, d.config,
                              lambda i, a: self._rollouts.run(d.x0, i, a, d.damping_scale),
                              rng,
                              start=d.start, set_aside=d.set_aside, deadline=deadline,
                              chunks=self._chunks)
        n = self._steps_per_period
        pred = res.predicted_xy[res.config, min(n, len(res.sequence)) - 1]
        dxy = (pred - d.obj_xy) if np.all(np.isfinite(pred)) else np.zeros(2)
        return _Decision(plan=res.sequence[:n].copy(), brakes=BRAKE_CONFIGS[res.config].copy(),
                         config=res.config, nominals=self._mppi_shift(res.nominals), dxy=dxy,
                         config_costs=tuple(float(c) for c in res.config_costs),
                         decision_ms=(time.perf_counter() - t0) * 1e3,
                         samples_used=res.samples_used,
                         cut=res.samples_used < self._params.per_config * NUM_CONFIGS)

    def _take(self, s: ControllerState, d: _Decision) -> None:
        """An inline decision at s.t_plan: in effect now ("instant") or at the next update."""
        if not self._delayed:
            self._apply(s, d)
            return
        self._record(s, d)
        if s.pending_plan is not None:
            s.plan, s.brakes, s.predicted_dxy = s.pending_plan, s.pending_brakes, s.pending_dxy
        else:  # the first decision: hold the last command until this plan takes effect
            self._hold_last_command(s)
        s.pending_plan, s.pending_brakes, s.pending_dxy = d.plan, d.brakes, d.dxy

    @classmethod
    def _apply(cls, s: ControllerState, d: _Decision) -> None:
        """The decision's plan runs from now."""
        s.plan, s.brakes, s.predicted_dxy = d.plan, d.brakes, d.dxy
        cls._record(s, d)

    @staticmethod
    def _record(s: ControllerState, d: _Decision) -> None:
        """What a decision sets besides its plan: configuration, warm start, costs, time."""
        s.config, s.nominals = d.config, d.nominals
        s.config_costs, s.decision_ms = d.config_costs, d.decision_ms
        s.decisions += 1
        s.cut_decisions += int(d.cut)
        s.samples_used = d.samples_used
        s.samples_used_total += d.samples_used
        s.samples_used_min = (d.samples_used if s.samples_used_min == 0
                              else min(s.samples_used_min, d.samples_used))

    @staticmethod
    def _hold_last_command(s: ControllerState) -> None:
        s.plan, s.predicted_dxy = s.plan[-1:].copy(), np.zeros(2)

    def _update_stall(self, s: ControllerState, obj_xy) -> bool:
        """The stall rule (scenario.controller.stall_decisions): counts decisions whose plan
        made less progress toward the goal (estimated) than its rollout predicted, by more than
        stall_shortfall; True (set the configuration aside) when the count reaches the limit.
        The same shortfall grows or shrinks the rollouts' damping scale
        (controller.rollout_damping_growth) and raises the servos' current
        (controller.push_boost)."""
        c = self._scenario.controller
        if c.stall_decisions == 0 and c.rollout_damping_growth == 1 and c.push_boost == 1:
            return False
        goal = self._mppi.goal
        if s.last_obj_xy is not None:
            before = np.linalg.norm(s.last_obj_xy - goal)
            predicted = before - np.linalg.norm(s.last_obj_xy + s.predicted_dxy - goal)
            actual = before - np.linalg.norm(obj_xy - goal)
            short = predicted - actual > c.stall_shortfall
            s.stalled = s.stalled + 1 if short else 0
            if c.rollout_damping_growth > 1:  # adaptive rollout resistance
                g = c.rollout_damping_growth
                s.damping_scale = (min(s.damping_scale * g, c.rollout_damping_max_scale)
                                   if short else max(s.damping_scale / g, 1.0))
                s.damping_scale_max = max(s.damping_scale_max, s.damping_scale)
            if c.push_boost > 1:
                self._update_push_boost(s, short, obj_xy)
        s.last_obj_xy = np.asarray(obj_xy, float).copy()
        if c.stall_decisions == 0:
            return False
        if s.stalled >= c.stall_decisions:
            s.stalled = 0
            return True
        return False

    def _update_push_boost(self, s: ControllerState, short: bool, obj_xy) -> None:
        """controller.push_boost: raised after push_boost_decisions short decisions in a row,
        held until the estimate is within push_boost_release of the goal."""
        c = self._scenario.controller
        s.push_short = s.push_short + 1 if short else 0
        if np.linalg.norm(np.asarray(obj_xy) - self._mppi.goal) < c.push_boost_release:
            s.current_factor, s.push_short = 1.0, 0
        elif s.push_short >= c.push_boost_decisions:
            s.current_factor = c.push_boost
        s.boosted_decisions += int(s.current_factor > 1.0)

    def _mppi_shift(self, nominals):
        return shift(nominals, self._steps_per_period)


def make_controller(scenario: Scenario, **kwargs) -> HybridMPPIController:
    """The controller for a scenario (same as the constructor; kept for symmetry with the
    station factory)."""
    return HybridMPPIController(scenario, **kwargs)


__all__ = ["HybridMPPIController", "ControllerState", "ControllerDiagnostics", "make_controller",
           "PHASE_APPROACH", "PHASE_CLOSE", "PHASE_MPPI", "NUM_CONFIGS"]
