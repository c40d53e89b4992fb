"""Hybrid MPPI math (pure numpy): selection + hysteresis, cost, averaging, warm start, and cost
reduction on a toy (non-Drake) rollout problem."""

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.control.mppi import (
    HybridMPPI,
    MPPIParams,
    config_costs_from_samples,
    sample_sequences,
    select_configuration,
    shift,
    trajectory_cost,
    weighted_average,
)
from drake_hand.control.rollout import BRAKE_CONFIGS
from drake_hand.scenario import load_scenario


def test_brake_configurations_one_free_joint_per_finger():
    assert BRAKE_CONFIGS.shape == (9, 6)
    assert np.all(BRAKE_CONFIGS[:, :3].sum(1) == 2) and np.all(BRAKE_CONFIGS[:, 3:].sum(1) == 2)
    assert len({tuple(b) for b in BRAKE_CONFIGS}) == 9


def test_first_decision_takes_the_cheapest():
    costs = np.array([5.0, 4.0, 3.0, 9.0, 2.5, 8.0, 7.0, 6.0, 3.1])
    assert select_configuration(costs, -1, 0.25) == 4


@pytest.mark.parametrize("best_cost, expect_switch", [
    (7.4, True),    # 26% cheaper than the current 10.0
    (7.5, True),    # exactly 25% cheaper
    (7.6, False),   # 24% cheaper: keep the current configuration
    (9.9, False),
])
def test_switch_only_if_25_percent_cheaper(best_cost, expect_switch):
    costs = np.full(9, 20.0)
    costs[3] = 10.0  # current
    costs[6] = best_cost
    k = select_configuration(costs, 3, 0.25)
    assert k == (6 if expect_switch else 3)


def test_hysteresis_sequence_over_decisions():
    table = [  # cost tables over successive decisions
        [3, 2, 4, 5, 5, 5, 5, 5, 5],   # first: cheapest = 1
        [1.8, 2, 4, 5, 5, 5, 5, 5, 5],  # 0 is 10% cheaper: stay on 1
        [1.4, 2, 4, 5, 5, 5, 5, 5, 5],  # 0 is 30% cheaper: switch to 0
        [1.4, 1.2, 4, 5, 5, 5, 5, 5, 5],  # 1 only 14% cheaper: stay on 0
    ]
    cur, seen = -1, []
    for c in table:
        cur = select_configuration(np.array(c, float), cur, 0.25)
        seen.append(cur)
    assert seen == [1, 1, 0, 0]


def test_set_aside_takes_the_cheapest_other_configuration():
    """The stall rule's selection: the current configuration is excluded even when cheapest."""
    costs = np.array([5.0, 4.0, 3.0, 9.0, 2.5, 8.0, 7.0, 6.0, 3.1])
    assert select_configuration(costs, 4, 0.25, set_aside=True) == 2
    assert select_configuration(costs, 4, 0.25) == 4
    assert select_configuration(costs, -1, 0.25, set_aside=True) == 4  # nothing to set aside


def test_cost_counts_missing_contacts_and_goal_distance():
    goal = np.array([0.045, 0.045])
    miss = np.array([[0, 0, 0], [2, 2, 2], [1, 0, 2], [0, 0, 0]])
    final = np.array([goal, goal, goal, goal + [0.003, 0.004]])  # last: 5 mm off
    J = trajectory_cost(miss, final, goal, c1=0.1, c2=200.0)
    np.testing.assert_allclose(J, [0.0, 0.6, 0.3, 200 * 0.005])


def test_weighted_average_per_configuration():
    acts = np.array([[[0.0, 0.0]], [[1.0, 1.0]], [[5.0, 5.0]], [[7.0, 7.0]]])
    idx = np.array([0, 0, 1, 1])
    costs = np.array([0.0, 10.0, 1.0, 1.0])
    avg, jmin, jmean = weighted_average(acts, costs, idx, 2, lambda_=0.1)
    np.testing.assert_allclose(avg[0], [[0.0, 0.0]], atol=1e-30)  # exp(-100) weight on the other
    np.testing.assert_allclose(avg[1], [[6.0, 6.0]])  # equal costs: plain mean
    np.testing.assert_allclose(jmin, [0.0, 1.0])
    np.testing.assert_allclose(config_costs_from_samples(costs, idx, 2), [0.0, 1.0])


def test_sampling_shapes_clip_and_nominal_first():
    rng = np.random.default_rng(0)
    nom = np.full((9, 10, 2), 11.9)
    idx, acts = sample_sequences(nom, 33, 0.5, -0.5, 12.0, rng)
    assert acts.shape == (297, 10, 2) and idx.shape == (297,)
    assert acts.max() <= 12.0 and acts.min() >= -0.5
    np.testing.assert_allclose(acts[::33], nom)  # sample 0 of each configuration


def test_shift_warm_start():
    nom = np.arange(9 * 4 * 2, dtype=float).reshape(9, 4, 2)
    s = shift(nom, 1)
    np.testing.assert_allclose(s[:, :3], nom[:, 1:])
    np.testing.assert_allclose(s[:, 3], nom[:, 3])


def test_mppi_reduces_cost_on_toy_problem():
    """Toy: the 'object' x moves by sum of (a_t - 1) * gain[k] over the horizon; the goal is x=0.3.
    From a bad initial sequence (all zeros), repeated decisions reduce the cost."""
    gain = np.linspace(0.002, 0.01, 9)
    goal = np.array([0.3, 0.0])

    def rollout(idx, acts):
        dx = np.cumsum((acts[..., 0] - 1.0) * gain[idx][:, None], axis=1)
        xy = np.stack([dx, np.zeros_like(dx)], axis=-1)
        return np.zeros(dx.shape), xy

    p = dc.replace(MPPIParams.from_scenario(load_scenario()), noise_std=1.0)
    mppi = HybridMPPI(p, goal)
    nom = mppi.initial_nominals([0.0, 0.0])
    rng = np.random.default_rng(3)
    cur, first = -1, None
    for it in range(15):
        res = mppi.plan(nom, cur, rollout, rng)
        cur = res.config
        if first is None:
            first = res.config_costs[cur]
        nom = res.nominals  # no shift: a fixed toy problem
    assert res.config_costs[cur] < 0.2 * first


def _toy_decision_problem():
    gain = np.linspace(0.002, 0.01, 9)
    goal = np.array([0.3, 0.0])

    def rollout(idx, acts):
        dx = np.cumsum((acts[..., 0] - 1.0) * gain[idx][:, None], axis=1)
        return np.zeros(dx.shape), np.stack([dx, np.zeros_like(dx)], axis=-1)

    p = dc.replace(MPPIParams.from_scenario(load_scenario()), noise_std=1.0)
    mppi = HybridMPPI(p, goal)
    return p, mppi, mppi.initial_nominals([0.0, 0.0]), rollout


def test_deadline_far_away_changes_nothing():
    """Rolled out in three batches with time to spare, a decision is the one-batch decision:
    the same samples, costs, averages and configuration."""
    p, mppi, nom, rollout = _toy_decision_problem()
    one = mppi.plan(nom, -1, rollout, np.random.default_rng(5))
    calls = []
    three = mppi.plan(nom, -1, lambda i, a: (calls.append(len(i)), rollout(i, a))[1],
                      np.random.default_rng(5), deadline=1e9, chunks=3,
                      clock=lambda: 0.0)
    assert one.samples_used == three.samples_used == p.per_config * 9
    assert calls == [p.per_config * 3] * 3 + [9]  # three batches, then the nine averages
    assert three.config == one.config
    np.testing.assert_allclose(np.sort(three.sample_costs), np.sort(one.sample_costs))
    np.testing.assert_allclose(three.nominals, one.nominals)
    np.testing.assert_allclose(three.config_costs, one.config_costs)


def test_deadline_cuts_a_slow_decision_to_its_first_batch():
    """Each batch takes one unit of a fake clock and the deadline is 1.5 units away: only the
    first batch runs (a share of every configuration, with its nominal and ramp samples), and
    the decision still averages, rolls out and chooses among all nine configurations."""
    p, mppi, nom, rollout = _toy_decision_problem()
    clock = [0.0]
    seen = []

    def slow(idx, acts):
        clock[0] += 1.0
        seen.append((idx.copy(), acts.copy()))
        return rollout(idx, acts)

    res = mppi.plan(nom, -1, slow, np.random.default_rng(5), deadline=1.5, chunks=3,
                    clock=lambda: clock[0])
    per = p.per_config // 3
    assert res.samples_used == 9 * per and len(seen) == 2  # one batch, then the averages
    idx, acts = seen[0]
    np.testing.assert_array_equal(np.bincount(idx, minlength=9), [per] * 9)
    _, want = sample_sequences(nom, p.per_config, p.noise_std, p.lo, p.hi,
                               np.random.default_rng(5), p.random_walk, p.max_step
                               if np.isfinite(p.max_step) else 0.0)
    first = want.reshape(9, p.per_config, *want.shape[1:])[:, :per].reshape(-1, *want.shape[1:])
    np.testing.assert_array_equal(acts, first)  # samples 0..per-1 of each, the nominal first
    np.testing.assert_array_equal(seen[1][0], np.arange(9))
    assert np.isfinite(res.config_costs).all() and 0 <= res.config < 9
