"""HybridMPPIController in closed loop with the simulated station (object pose from ground truth,
i.e. fiducial-like): ports, the approach phase, and MPPI near the goal."""

import dataclasses as dc
import threading
import time

import numpy as np
import pytest

from drake_hand.control.controller import PHASE_MPPI, ControllerState, HybridMPPIController
from drake_hand.experiments.wiring import ClosedLoop, mid_task_state


def test_ports(scenario):
    c = HybridMPPIController(scenario, workers=1)
    sizes = {c.get_input_port(i).get_name(): c.get_input_port(i).size()
             for i in range(c.num_input_ports())}
    assert sizes == {"joint_position_measured": 6, "motor_position_measured": 2,
                     "object_pose_estimated": 3}
    outs = {c.get_output_port(i).get_name(): c.get_output_port(i).size()
            for i in range(c.num_output_ports()) if c.get_output_port(i).get_data_type().name
            == "kVectorValued"}
    assert outs == {"motor_position_command": 2, "brake_command": 6,
                    "motor_current_factor": 2, "predicted_object_displacement": 2}
    diag = c.GetOutputPort("diagnostics").Eval(c.CreateDefaultContext())
    assert diag.phase == 0 and diag.config == -1 and diag.t_contact == -1.0
    ctx = c.CreateDefaultContext()
    assert ctx.num_abstract_states() == 1  # all mutable state lives in the Context
    np.testing.assert_allclose(c.GetOutputPort("brake_command").Eval(ctx), np.ones(6))


def test_stall_rule_counts_shortfalls_and_sets_aside(scenario):
    """Constructed decisions: a plan predicting 3 mm toward the goal while the estimate moves
    0.5 mm counts as a shortfall; the third in a row sets the configuration aside and resets
    the count; a decision that delivers its prediction resets it; 0 turns the rule off."""
    c = HybridMPPIController(scenario, workers=1)
    goal = np.asarray(scenario.object.goal_xy, float)
    s = ControllerState()
    xy = goal - [0.02, 0.0]
    assert c._update_stall(s, xy) is False  # no previous decision yet
    verdicts = []
    for _ in range(4):
        s.predicted_dxy = np.array([0.003, 0.0])
        xy = xy + [0.0005, 0.0]
        verdicts.append(c._update_stall(s, xy))
    assert verdicts == [False, False, True, False] and s.stalled == 1
    s.predicted_dxy = np.array([0.003, 0.0])
    assert c._update_stall(s, xy + [0.0028, 0.0]) is False and s.stalled == 0
    # Moving the predicted distance the wrong way is a shortfall too.
    s.predicted_dxy = np.array([0.003, 0.0])
    c._update_stall(s, s.last_obj_xy - [0.003, 0.0])
    assert s.stalled == 1
    off = HybridMPPIController(dc.replace(scenario, controller=dc.replace(
        scenario.controller, stall_decisions=0)), workers=1)
    s = ControllerState()
    off._update_stall(s, xy)
    for _ in range(5):
        s.predicted_dxy = np.array([0.003, 0.0])
        assert off._update_stall(s, xy) is False


def test_push_boost_raises_the_current_after_shortfalls_and_releases_near_the_goal(scenario):
    """controller.push_boost = 2: the motor_current_factor output is 1 until three decisions
    in a row fall short, then 2 through a decision that delivers (a push that started), back
    to 1 within push_boost_release of the goal; off (1), it never rises."""
    scenario.servo.current_boost_max = 2.0
    scenario.controller.push_boost = 2.0
    c = HybridMPPIController(scenario, workers=1)
    ctx = c.CreateDefaultContext()
    goal = np.asarray(scenario.object.goal_xy, float)
    s = c.get_state(ctx)

    def factor(controller, context):  # the output for the state as updated in place
        context.get_mutable_abstract_state(0).set_value(s)
        return list(controller.GetOutputPort("motor_current_factor").Eval(context))

    xy = goal - [0.04, 0.0]
    c._update_stall(s, xy)
    factors = []
    for step in (0.0, 0.0, 0.0, 0.003, 0.0):  # three stalls, a delivered push, a stall
        s.predicted_dxy = np.array([0.003, 0.0])
        xy = xy + [step, 0.0]
        c._update_stall(s, xy)
        factors.append(factor(c, ctx)[0])
    assert factors == [1.0, 1.0, 2.0, 2.0, 2.0] and s.boosted_decisions == 3
    s.predicted_dxy = np.array([0.003, 0.0])
    c._update_stall(s, goal - [0.005, 0.0])  # within 10 mm of the goal
    assert factor(c, ctx) == [1.0, 1.0]
    off = HybridMPPIController(dc.replace(scenario, controller=dc.replace(
        scenario.controller, push_boost=1.0)), workers=1)
    ctx = off.CreateDefaultContext()
    s = off.get_state(ctx)
    for _ in range(5):
        s.predicted_dxy = np.array([0.003, 0.0])
        off._update_stall(s, xy)
    assert factor(off, ctx) == [1.0, 1.0] and s.boosted_decisions == 0


def test_push_boost_above_the_servo_maximum_is_refused(scenario):
    from drake_hand.scenario import ScenarioError, validate

    scenario.controller.push_boost = 2.0
    with pytest.raises(ScenarioError, match=r"controller.push_boost = 2.0.*current_boost_max"):
        validate(scenario)


def test_rollout_damping_grows_on_shortfalls_and_shrinks_back(scenario):
    """controller.rollout_damping_growth: each decision whose plan fell short multiplies the
    rollouts' damping scale (capped), each that did not divides it (floored at 1); the scale
    reaches the rollouts with the decision's input; off (1) it stays 1."""
    ctrl = dc.replace(scenario.controller, rollout_damping_growth=1.5, rollout_damping_max_scale=3.0)
    c = HybridMPPIController(dc.replace(scenario, controller=ctrl), rollouts=_ToyRollouts())
    goal = np.asarray(scenario.object.goal_xy, float)
    s = ControllerState()
    xy = goal - [0.02, 0.0]
    c._update_stall(s, xy)
    scales = []
    for _ in range(4):  # predicted 3 mm, moved 0.5 mm: short
        s.predicted_dxy = np.array([0.003, 0.0])
        xy = xy + [0.0005, 0.0]
        c._update_stall(s, xy)
        scales.append(s.damping_scale)
    np.testing.assert_allclose(scales, [1.5, 2.25, 3.0, 3.0])
    for want in (2.0, 1.0 / 0.75, 1.0):  # delivered: back down, not below 1
        s.predicted_dxy = np.array([0.003, 0.0])
        xy = xy + [0.003, 0.0]
        c._update_stall(s, xy)
        assert s.damping_scale == pytest.approx(want)
    assert s.damping_scale_max == 3.0
    s.damping_scale = 2.0
    q, m = np.zeros(6), np.array([1.0, 1.0])
    assert c._decision_input(s, q, m, np.r_[xy, 0.0], False).damping_scale == 2.0
    off = HybridMPPIController(scenario, rollouts=_ToyRollouts())
    s = ControllerState()
    off._update_stall(s, xy)
    s.predicted_dxy = np.array([0.003, 0.0])
    off._update_stall(s, xy)
    assert s.damping_scale == 1.0


def test_approach_ends_in_contact_at_initial_pose(scenario):
    """The approach switches to MPPI between 2 and 7 s, with the cylinder (seen just before the
    switch, i.e. before MPPI's first action) within 6 mm of its initial pose."""
    cl = ClosedLoop(scenario, workers=1)
    switched = obj_before = None
    while cl.sim.context.get_time() < 8.0:
        obj_before = cl.out("sim.object_pose")[:2]
        cl.advance(0.2)
        d = cl.diagnostics()
        if d.phase == PHASE_MPPI:
            switched = d
            break
    assert switched is not None, "approach never switched to MPPI"
    t_contact = switched.t_contact
    assert 2.0 < t_contact < 7.0
    assert np.linalg.norm(obj_before - np.asarray(scenario.object.initial_xy)) < 0.006


def test_approach_contact_at_switch_instant(scenario):
    """Runs to just before the switch and checks the station's contact results there."""
    cl = ClosedLoop(scenario, workers=1)
    tips_at_switch = None
    prev_tips = 0
    while cl.sim.context.get_time() < 8.0:
        prev_tips = cl.tips_in_contact()
        cl.advance(0.2)
        if cl.diagnostics().phase == PHASE_MPPI:
            tips_at_switch = prev_tips
            break
    # The decision at the switch time saw the state after the previous advance.
    assert tips_at_switch is not None
    assert tips_at_switch == 2


def test_mppi_reaches_the_goal_from_a_few_mm_away(scenario):
    """Fiducial-like (ground-truth pose) closed loop from a grasp 3 mm short of the goal: the
    object reaches the goal by the paper's test (horizontal distance < 1 mm), checked at the
    trial runner's 0.1 s sampling, within 4 s."""
    start = mid_task_state(scenario, xy=(0.042, 0.045))
    cl = ClosedLoop(scenario, initial=start)
    goal_x = scenario.object.goal_xy[0]
    dx = []
    for _ in range(40):
        cl.advance(0.1)
        dx.append(abs(cl.out("sim.object_pose")[0] - goal_x))
        if dx[-1] < scenario.task.success_distance:
            break
    d = cl.diagnostics()
    assert 0 <= d.config < 9 and d.decision_ms > 0
    assert min(dx) < scenario.task.success_distance, dx
    pred = cl.controller.GetOutputPort("predicted_object_displacement").Eval(
        cl.controller.GetMyContextFromRoot(cl.sim.context))
    assert np.all(np.isfinite(pred)) and np.linalg.norm(pred) < 0.02

class _ToyRollouts:
    """A stand-in rollout engine: the object's x follows the left motor's distance above
    1 rad (so MPPI winds it), both tips always in contact."""

    def start_state(self, q, m, obj):
        return np.asarray(obj, float)

    def run(self, x0, idx, acts, damping_scale=1.0):
        xy = np.zeros(acts.shape[:2] + (2,))
        xy[..., 0] = x0[0] + 0.01 * (acts[..., 0] - 1.0)
        xy[..., 1] = x0[1]
        return np.zeros(acts.shape[:2]), xy

    def close(self):
        pass


class _GatedRollouts(_ToyRollouts):
    """The toy, but each batch waits until the test opens the gate (a slow decision)."""

    def __init__(self):
        self.gate = threading.Event()

    def run(self, x0, idx, acts, damping_scale=1.0):
        assert self.gate.wait(10.0), "the test never opened the gate"
        return super().run(x0, idx, acts)


def _toy_controller(scenario, rollouts, decisions):
    ctrl = HybridMPPIController(scenario, rollouts=rollouts, skip_approach=True,
                                decisions=decisions)
    ctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("joint_position_measured").FixValue(ctx, np.zeros(6))
    ctrl.GetInputPort("motor_position_measured").FixValue(ctx, np.array([1.0, 1.0]))
    ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, [0.0, 0.045, 0.0])
    return ctrl, ctx


def _decide(ctrl, ctx, t):
    ctx.SetTime(t)
    ctrl._update(ctx, ctx.get_mutable_state())


def test_latency_next_period_applies_a_decision_one_period_later(scenario):
    """With controller.latency next_period the plan computed at t starts at t + period (the
    previous plan runs meanwhile); with instant it starts at t."""
    out = {}
    for latency in ("next_period", "instant"):
        s = dc.replace(scenario, controller=dc.replace(scenario.controller, latency=latency))
        ctrl = HybridMPPIController(s, rollouts=_ToyRollouts(), skip_approach=True)
        ctx = ctrl.CreateDefaultContext()
        start = np.array([1.0, 1.0])
        ctrl.GetInputPort("joint_position_measured").FixValue(ctx, np.zeros(6))
        ctrl.GetInputPort("motor_position_measured").FixValue(ctx, start)
        ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, [0.0, 0.045, 0.0])
        cmd = ctrl.GetOutputPort("motor_position_command")
        period = 1.0 / s.controller.rate_hz
        _decide(ctrl, ctx, 0.0)
        first = ctrl.get_state(ctx)
        ctx.SetTime(period - 1e-3)
        out[latency] = (np.array(cmd.Eval(ctx)), first)
        _decide(ctrl, ctx, period)
        ctx.SetTime(period)
        out[latency] += (np.array(cmd.Eval(ctx)), ctrl.get_state(ctx))
    held, first, at_period, second = out["next_period"]
    np.testing.assert_allclose(held, [0.0, 0.0])  # nothing commanded before the first decision
    assert first.pending_plan is not None
    np.testing.assert_allclose(at_period, first.pending_plan[0])  # the decision at 0, now
    instant_before, instant_first, _, _ = out["instant"]
    np.testing.assert_allclose(instant_before, instant_first.plan[-1])
    assert instant_first.pending_plan is None
    # the toy rewards winding the left motor: the first plan moves it from the held command
    # (rate-limited from 0), so the checks above compare different commands
    assert first.pending_plan[-1][0] > 0.05


def test_concurrent_decisions_give_the_inline_commands(scenario):
    """Decisions in the worker thread ("concurrent", the next update waits for them) command
    exactly what inline next-period decisions command, period after period, while the
    estimate moves (the stall rule and the warm start see the same history)."""
    period = 1.0 / scenario.controller.rate_hz
    cmds = {}
    for mode in ("inline", "concurrent"):
        ctrl, ctx = _toy_controller(scenario, _ToyRollouts(), mode)
        cmd = ctrl.GetOutputPort("motor_position_command")
        out = []
        for k in range(6):
            ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, [0.001 * k, 0.045, 0.0])
            _decide(ctrl, ctx, k * period)
            for dt in (0.0, 0.5 * period, period - 1e-3):
                ctx.SetTime(k * period + dt)
                out.append(np.array(cmd.Eval(ctx)))
        ctrl.close()
        cmds[mode] = np.array(out)
    np.testing.assert_array_equal(cmds["concurrent"], cmds["inline"])
    assert np.ptp(cmds["inline"][:, 0]) > 0.05  # the commands do change over the periods


def test_realtime_decisions_never_wait(scenario):
    """"realtime": an update at which the running decision is not done returns at once, counts
    a late period and holds the running plan's last command; the decision takes effect at the
    first update after it is done, and the next one starts there."""
    period = 1.0 / scenario.controller.rate_hz
    toy = _GatedRollouts()
    ctrl, ctx = _toy_controller(scenario, toy, "realtime")
    cmd = ctrl.GetOutputPort("motor_position_command")
    _decide(ctrl, ctx, 0.0)  # starts decision 0; nothing to apply yet
    first = ctrl.get_state(ctx).in_flight
    assert first is not None and not first.future.done()
    held = np.array(cmd.Eval(ctx))
    _decide(ctrl, ctx, period)  # decision 0 still waits at the gate: late, no wait
    s = ctrl.get_state(ctx)
    assert s.late_periods == 1 and s.in_flight is first
    ctx.SetTime(period + 0.5 * period)
    np.testing.assert_array_equal(cmd.Eval(ctx), held)
    assert ctrl.GetOutputPort("diagnostics").Eval(ctx).late_periods == 1
    toy.gate.set()
    first.future.result(timeout=10.0)
    _decide(ctrl, ctx, 2 * period)  # decision 0 takes effect; decision 1 starts
    s = ctrl.get_state(ctx)
    assert s.late_periods == 1 and s.in_flight is not first and s.t_plan == 2 * period
    np.testing.assert_array_equal(s.plan, first.future.result().plan)
    assert np.abs(s.plan[-1] - held).max() > 0.01
    ctrl.close()


class _SlowRollouts(_ToyRollouts):
    """The toy, each batch taking most of a control period (a loaded machine)."""

    def run(self, x0, idx, acts, damping_scale=1.0):
        time.sleep(0.15)
        return super().run(x0, idx, acts)


def test_realtime_decisions_stop_sampling_at_the_deadline(scenario):
    """controller.realtime_deadline: a realtime decision whose first batch of samples took
    0.15 s of a 0.2 s period rolls out no second one (it would end past 0.85 of the period),
    and the diagnostics count it; inline decisions roll out every sample however long."""
    period = 1.0 / scenario.controller.rate_hz
    per = scenario.controller.samples // 9
    used = {}
    for mode in ("inline", "realtime"):
        ctrl, ctx = _toy_controller(scenario, _SlowRollouts(), mode)
        _decide(ctrl, ctx, 0.0)
        if mode == "realtime":
            ctrl.get_state(ctx).in_flight.future.result(timeout=10.0)
            _decide(ctrl, ctx, period)  # takes effect, and its counts are recorded
        d = ctrl.GetOutputPort("diagnostics").Eval(ctx)
        used[mode] = (d.samples_used, d.cut_decisions, d.decisions)
        ctrl.close()
    assert used["inline"] == (9 * per, 0, 1)
    first = sum(j * scenario.controller.realtime_chunks // per == 0 for j in range(per))
    assert used["realtime"] == (9 * first, 1, 1)


def test_background_decisions_need_next_period_latency(scenario):
    s = dc.replace(scenario, controller=dc.replace(scenario.controller, latency="instant"))
    with pytest.raises(ValueError, match="latency"):
        HybridMPPIController(s, rollouts=_ToyRollouts(), decisions="realtime")
    with pytest.raises(ValueError, match="decisions"):
        HybridMPPIController(scenario, rollouts=_ToyRollouts(), decisions="sometimes")


def test_latency_compensation_starts_rollouts_where_the_running_plan_ends(scenario):
    """With controller.latency_compensation a decision's rollouts start from the rollout model's
    state after the plan that runs until the new one takes effect (one period of it, in the
    current configuration), not from the measured state; without it, from the measured state."""
    q, m, obj = mid_task_state(scenario, xy=(0.0, 0.045))
    inputs = {}
    for compensate in (False, True):
        s = dc.replace(scenario, controller=dc.replace(scenario.controller,
                                                       latency_compensation=compensate))
        ctrl = HybridMPPIController(s, skip_approach=True)
        ctx = ctrl.CreateDefaultContext()
        ctrl.GetInputPort("joint_position_measured").FixValue(ctx, q)
        ctrl.GetInputPort("motor_position_measured").FixValue(ctx, m)
        ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, obj)
        _decide(ctrl, ctx, 0.0)  # the first decision: its plan is pending
        state = dc.replace(ctrl.get_state(ctx))
        inputs[compensate] = (ctrl._decision_input(state, q, m, obj, False), state, ctrl)
    plain, _, ctrl = inputs[False]
    comp, state, ctrl_c = inputs[True]
    engine = ctrl_c.rollouts
    measured = engine.start_state(q, m, obj)
    np.testing.assert_array_equal(plain.x0, measured)
    np.testing.assert_array_equal(plain.obj_xy, obj[:2])
    want = engine.advance(measured, state.config, state.pending_plan)
    np.testing.assert_array_equal(comp.x0, want)
    xy = engine.object_pose_from_states(want[:, None])[0][0]
    np.testing.assert_array_equal(comp.obj_xy, xy)
    # the pending plan winds the motors: the predicted start differs from the measured one
    motors = [j.position_start() for j in engine.handles.motors]
    assert np.max(np.abs(comp.x0[motors] - measured[motors])) > 1e-3


def _close_phase_with_biased_estimate(scenario, offset_xy):
    """Runs the approach and the close phase with the controller fed the true object pose plus
    `offset_xy` (m; a biased estimate); returns (the object's true displacement from the
    start to MPPI's first decision (m, (2,)), the controller's diagnostics then)."""
    cl = ClosedLoop(scenario, workers=1, truth_offset=(*offset_xy, 0.0))
    start = cl.out("sim.object_pose")[:2]
    while cl.sim.context.get_time() < 10.0 and cl.diagnostics().phase != PHASE_MPPI:
        cl.advance(0.1)
    assert cl.diagnostics().phase == PHASE_MPPI, "the close phase never ended"
    return cl.out("sim.object_pose")[:2] - start, cl.diagnostics()


def test_close_phase_stops_a_finger_on_its_tendon_tension(scenario):
    """An estimate 5 mm nearer the palm puts both pads' gaps at the estimate 5 mm beyond the
    true object they already touch: the estimate alone (close_contact_tension 0) lets both
    fingers wind on for the whole close timeout and squeeze the object toward the palm; with
    the default stop the servos' lag stops them after one period, so the object moves hardly
    more than in an unbiased close. Unbiased, the estimate's touch ends the close first and
    the tension never stops a finger."""
    assert scenario.controller.close_contact_tension > 0  # the stop is on by default
    off = dc.replace(scenario, controller=dc.replace(scenario.controller,
                                                     close_contact_tension=0.0))
    moved_off, d_off = _close_phase_with_biased_estimate(off, (0.0, -0.005))
    assert np.linalg.norm(moved_off) > 0.005 and d_off.close_load_stops == 0
    moved_on, d_on = _close_phase_with_biased_estimate(scenario, (0.0, -0.005))
    assert d_on.close_load_stops == 2
    assert np.linalg.norm(moved_on) < 0.5 * np.linalg.norm(moved_off)
    assert d_on.t_contact < d_off.t_contact - 2.0
    moved_true, d_true = _close_phase_with_biased_estimate(scenario, (0.0, 0.0))
    assert d_true.close_load_stops == 0
    assert np.linalg.norm(moved_on - moved_true) < 0.001  # one blocked period's push at most


def test_close_phase_fields_are_checked(scenario):
    from drake_hand.scenario import ScenarioError, validate

    scenario.controller.close_contact_tension = -1.0
    with pytest.raises(ScenarioError, match="controller.close_contact_tension = -1.0"):
        validate(scenario)
    scenario.controller.close_contact_tension = 0.0
    scenario.controller.close_rate = 0.0
    with pytest.raises(ScenarioError, match="controller.close_rate = 0.0"):
        validate(scenario)
