"""The rollout engine: helper processes and direct stepping give the same rollouts as one
BatchEval process; the paper's selection rule and the counts it implies."""

from __future__ import annotations

import dataclasses as dc
import os
from pathlib import Path

import numpy as np
import pytest

from drake_hand.allocator import ALLOCATOR_ENV, mimalloc_library
from drake_hand.control.mppi import HybridMPPI, MPPIParams, trajectory_cost
from drake_hand.control.rollout import RolloutEngine
from drake_hand.experiments.wiring import mid_task_state


@pytest.fixture(scope="module")
def start_and_actions():
    from drake_hand.scenario import load_scenario

    s = load_scenario()
    start = mid_task_state(s, xy=(0.0, 0.045))
    rng = np.random.default_rng(0)
    idx = np.repeat(np.arange(9), 3)
    acts = start[1][None, None, :] + np.cumsum(rng.normal(0, 0.05, (27, 10, 2)), axis=1)
    return s, start, idx, acts


def test_processes_and_direct_stepping_match_batch_eval(start_and_actions):
    s, start, idx, acts = start_and_actions
    batch = RolloutEngine(s, processes=1, workers=2)
    direct = RolloutEngine(s, processes=1, workers=1)
    split = RolloutEngine(s, processes=2, workers=1)  # two helpers, this process waits
    beside = RolloutEngine(s, processes=2, workers=1, local=True, allocator="system")
    try:
        ref = batch.run(batch.start_state(*start), idx, acts)
        for engine in (direct, split, beside):
            miss, xy = engine.run(engine.start_state(*start), idx, acts)
            np.testing.assert_array_equal(miss, ref[0])
            np.testing.assert_allclose(xy, ref[1], rtol=0, atol=1e-12)
        # the helpers' allocator changes nothing: bitwise the rollouts of this process
        want = direct.run(direct.start_state(*start), idx, acts)
        got = split.run(split.start_state(*start), idx, acts)
        np.testing.assert_array_equal(got[1], want[1])
        np.testing.assert_array_equal(got[0], want[0])
        # the pushes move the object: the comparison is not between resting states
        assert np.abs(ref[1][:, -1] - start[2][:2]).max() > 1e-3
        assert split._helpers is not None and len(split._helpers._procs) == 2
        assert beside._helpers is not None and len(beside._helpers._procs) == 1
        procs = list(split._helpers._procs)
        if mimalloc_library() is not None:
            assert split.allocator == "mimalloc"
            for proc in procs:  # preloaded in each helper
                assert "libmimalloc" in Path(f"/proc/{proc.pid}/maps").read_text()
            if "libmimalloc" not in os.environ.get("LD_PRELOAD", ""):
                assert beside.allocator == "system"
                assert "libmimalloc" not in Path("/proc/self/maps").read_text()
    finally:
        split.close()
        beside.close()
    assert all(p.poll() is not None for p in procs)  # close() stopped the helpers


def test_a_helper_that_dies_at_start_is_reported(start_and_actions, monkeypatch):
    import drake_hand.control.rollout as rollout

    s = start_and_actions[0]
    env = dict(os.environ, LD_PRELOAD="/nonexistent/libmimalloc.so.3")
    monkeypatch.setattr(rollout, "helper_environment", lambda allocator=None: (env, "mimalloc"))
    monkeypatch.setattr(rollout.sys, "executable", "/bin/false")  # exits at once
    engine = RolloutEngine(s, processes=1, local=False)
    try:
        with pytest.raises(RuntimeError, match=f"failed to start.*{ALLOCATOR_ENV}=system"):
            engine.run(np.zeros(3), np.arange(2), np.zeros((2, 10, 2)))
    finally:
        engine.close()


def _toy_rollout(calls):
    gain = np.linspace(0.002, 0.01, 9)

    def rollout(idx, acts):
        calls.append(len(idx))
        dx = np.cumsum((acts[..., 0] - 1.0) * gain[idx][:, None], axis=1)
        miss = (acts[..., 1] > 1.0).astype(float)  # "out of contact" above 1 rad
        return miss, np.stack([dx, np.zeros_like(dx)], axis=-1)
    return rollout


@pytest.mark.parametrize("selection", ["averages", "min_sample"])
def test_selection_rule_costs_and_rollout_count(selection, start_and_actions):

    s = start_and_actions[0]
    p = dc.replace(MPPIParams.from_scenario(s), selection=selection, noise_std=0.3,
                   max_step=np.inf)
    goal = np.array([0.05, 0.0])
    mppi = HybridMPPI(p, goal)
    calls = []
    rollout = _toy_rollout(calls)
    res = mppi.plan(mppi.initial_nominals([1.0, 0.9]), -1, rollout, np.random.default_rng(1))
    assert sum(calls) == p.rollouts_per_decision
    assert p.rollouts_per_decision == 297 + (9 if selection == "averages" else 1)
    if selection == "averages":
        # each configuration's cost is its averaged sequence's own rolled-out cost
        miss, xy = _toy_rollout([])(np.arange(9), res.nominals)
        want = trajectory_cost(miss, xy[:, -1], goal, p.c1, p.c2)
        np.testing.assert_allclose(res.config_costs, want)
        assert np.all(np.isfinite(res.predicted_xy))
        assert res.config == int(np.argmin(want))
    else:
        per = p.per_config
        want = [res.sample_costs[k * per:(k + 1) * per].min() for k in range(9)]
        np.testing.assert_allclose(res.config_costs, want)
        assert np.isfinite(res.predicted_xy[res.config]).all()
        assert np.isnan(np.delete(res.predicted_xy, res.config, axis=0)).all()


def assert_near_then_far(near, mixed, far, x0, acts, n_near):
    """`mixed`'s rollout of the first action sequence in configuration 0: its first `n_near`
    horizon steps are `near`'s to the bit, the rest `far`'s continued from there (and differ
    from `near`'s). Returns the mixed rollout's states."""
    a = np.clip(acts[:1], near.lo, near.hi)
    want_near = near._step_direct(0, x0, a)
    got = mixed._step_direct(0, x0, a)
    np.testing.assert_array_equal(got[:, :n_near], want_near[:, :n_near])
    want_far = far._step_direct(0, want_near[:, n_near - 1, 0], a[:, n_near:])
    np.testing.assert_array_equal(got[:, n_near:], want_far)
    assert not np.array_equal(got[:, n_near:], want_near[:, n_near:])
    return got


def test_second_approximation_beyond_the_first_period(start_and_actions):
    """rollout_contact_approximation_beyond_period: the first control period's steps are the
    first approximation's to the bit, the rest are the second's continued from there."""

    s, start, _, acts = start_and_actions

    def engine(first, beyond):
        c = dc.replace(s.controller, rollout_contact_approximation=first,
                       rollout_contact_approximation_beyond_period=beyond)
        return RolloutEngine(dc.replace(s, controller=c), processes=1, workers=1)

    similar, hybrid, lagged = (engine("similar", ""), engine("similar", "lagged"),
                               engine("lagged", ""))
    assert hybrid.near_horizon_steps == 2 and len(hybrid._models) == 2
    assert len(similar._models) == 1
    assert_near_then_far(similar, hybrid, lagged, similar.start_state(*start), acts, 2)


def test_coarser_time_step_beyond_the_first_period(start_and_actions):
    """rollout_time_step_beyond_period: with 0.2 s horizon steps (the paper's 2 s lookahead)
    the first period's two 0.1 s plant steps are the fine plant's to the bit, and each later
    horizon step is one 0.2 s step of a coarse plant continued from there (11 steps, not 20)."""

    s, start, _, acts = start_and_actions

    def engine(time_step, beyond):
        c = dc.replace(s.controller, horizon_step=0.2, rollout_time_step=time_step,
                       rollout_time_step_beyond_period=beyond)
        return RolloutEngine(dc.replace(s, controller=c), processes=1, workers=1)

    fine, mixed, coarse = engine(0.1, 0.0), engine(0.1, 0.2), engine(0.2, 0.0)
    assert mixed.near_horizon_steps == 1 and len(mixed._models) == 2
    assert [m.substeps for m in mixed._models] == [2, 1]
    assert (fine.plant_steps_per_rollout(10), mixed.plant_steps_per_rollout(10),
            coarse.plant_steps_per_rollout(10)) == (20, 11, 10)
    x0 = fine.start_state(*start)
    got = assert_near_then_far(fine, mixed, coarse, x0, acts, 1)
    # the batch path takes each model's own number of plant steps too
    batch = RolloutEngine(mixed.scenario, processes=1, workers=2)
    np.testing.assert_allclose(batch._step_batch(0, x0, np.clip(acts[:1], fine.lo, fine.hi)),
                               got, rtol=0, atol=1e-12)


def test_damping_scale_resists_the_push_and_reaches_the_helpers(start_and_actions):
    """A larger planar damping (controller.rollout_damping_growth's scale) moves the rollout
    object less under the same pushes; the helpers apply the scale sent with the batch, and
    scale 1 afterwards gives back the model's rollouts bitwise."""
    s, start, idx, acts = start_and_actions
    direct = RolloutEngine(s, processes=1, workers=1)
    split = RolloutEngine(s, processes=2, workers=1)
    try:
        x0 = direct.start_state(*start)
        _, xy1 = direct.run(x0, idx, acts)
        _, xy3 = direct.run(x0, idx, acts, damping_scale=3.0)
        moved = lambda xy: np.linalg.norm(xy[:, -1] - start[2][:2], axis=1)  # noqa: E731
        assert np.median(moved(xy3)) < 0.8 * np.median(moved(xy1))
        np.testing.assert_array_equal(split.run(x0, idx, acts, damping_scale=3.0)[1], xy3)
        np.testing.assert_array_equal(direct.run(x0, idx, acts)[1], xy1)
        np.testing.assert_array_equal(split.run(x0, idx, acts)[1], xy1)
    finally:
        split.close()
