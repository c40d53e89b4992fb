"""Hybrid MPPI (paper section III-D), pure numpy.

The action is (motor commands (2,), brakes (6,)); only the 9 brake configurations with exactly
one brake off per finger are used (rollout.BRAKE_CONFIGS). Every action sequence keeps one brake
configuration over the whole horizon. Per configuration k there is a nominal motor sequence
(T, 2) (the warm start); `samples / 9` sequences are drawn around it with Gaussian motor noise
(clipped to the servo's position limits; sample 0 of each configuration is the nominal itself)
and rolled out; the cost-weighted average per configuration, with weights
exp(-(J - min J) / lambda) taken over that configuration's samples, becomes its new nominal.

Configuration cost (`MPPIParams.selection`): "averages" (the paper's rule, the default) rolls
out each configuration's averaged sequence (one more batch of 9 rollouts: samples + 9 per
decision) and takes its cost; "min_sample" takes the minimum sample cost of the configuration
(what the cost of its averaged sequence approaches for small lambda) and rolls out only the
chosen configuration's averaged sequence (samples + 1). Either way the rolled-out averages give
the object path each predicts (`PlanResult.predicted_xy`).

A deadline (`plan(deadline=...)`, the real-time controller's `controller.realtime_deadline`)
makes the decision anytime: the samples are rolled out in `chunks` batches, each holding a
share of every configuration's samples (the first one its nominal and ramp samples), and no
further batch starts once the time it took would pass the deadline; the averages then come
from the samples rolled out (`PlanResult.samples_used`).

Selection: first decision, the cheapest configuration; afterwards switch only when another
configuration is at least `switch_threshold` (phi = 25%) cheaper than the current one, i.e.
J_other <= (1 - phi) * J_current.

Cost of a trajectory: J = c1 * sum_{t=1..T} (fingertips not touching the object after step t)
+ c2 * |x_goal - x_T| (planar Euclidean distance in metres of the object's final position).
"""

from __future__ import annotations

import dataclasses as dc
import time
from typing import Callable

import numpy as np

NUM_CONFIGS = 9


@dc.dataclass(frozen=True)
class MPPIParams:
    """The decision's parameters; their values (and defaults) live in the scenario's
    `controller` and `servo` sections (`from_scenario`)."""

    samples: int  # rollouts per decision, split evenly over the configurations
    horizon: int  # T, steps per sequence
    lambda_: float  # MPPI temperature
    c1: float  # cost per fingertip out of contact per step
    c2: float  # cost per metre of final goal distance
    switch_threshold: float  # phi: switch only to a configuration this much cheaper
    noise_std: float  # rad, per-step motor noise of the samples
    random_walk: bool  # the noise is a random walk over the horizon
    ramp_samples: bool  # some samples are full-speed ramps (see sample_sequences)
    max_step: float  # rad per horizon step: the servos' profile velocity (inf: unlimited)
    lo: float  # rad, motor position limits
    hi: float
    selection: str  # configuration costs: "averages" (paper) or "min_sample"

    num_configs = NUM_CONFIGS

    @staticmethod
    def from_scenario(scenario) -> "MPPIParams":
        """From a `drake_hand.scenario.Scenario` (read by attribute; not imported here)."""
        c = scenario.controller
        lo, hi = scenario.servo.position_limits
        return MPPIParams(samples=c.samples, horizon=c.horizon, lambda_=c.lambda_, c1=c.c1,
                          c2=c.c2, switch_threshold=c.switch_threshold,
                          noise_std=c.motor_noise_std, random_walk=c.random_walk_noise,
                          ramp_samples=c.ramp_samples,
                          max_step=(scenario.servo.profile_velocity * c.horizon_step
                                    if scenario.servo.profile_velocity > 0 else np.inf),
                          lo=lo, hi=hi, selection=c.selection)

    @property
    def per_config(self) -> int:
        return max(1, self.samples // self.num_configs)

    @property
    def rollouts_per_decision(self) -> int:
        """Rollouts of one `HybridMPPI.plan`: the samples, then 9 averages or the chosen one."""
        return self.per_config * self.num_configs + (
            self.num_configs if self.selection == "averages" else 1)


def trajectory_cost(not_in_contact, final_xy, goal_xy, c1: float, c2: float) -> np.ndarray:
    """J per trajectory: not_in_contact (n, T) counts (0..2), final_xy (n, 2) metres."""
    miss = np.atleast_2d(np.asarray(not_in_contact, float))
    d = np.linalg.norm(np.atleast_2d(final_xy) - np.asarray(goal_xy, float)[None, :2], axis=1)
    return c1 * miss.sum(axis=1) + c2 * d


RAMP_DIRECTIONS = np.array([[1, -1], [-1, 1], [1, 0], [0, -1], [-1, 0], [0, 1], [1, 1],
                            [-1, -1]], dtype=float)


def sample_sequences(nominals, per_config: int, noise_std: float, lo: float, hi: float,
                     rng: np.random.Generator, random_walk: bool = False,
                     ramp_step: float = 0.0):
    """nominals (K, T, 2) -> (config_idx (K*per_config,), actions (K*per_config, T, 2)).

    Sample 0 of every configuration is its nominal (noise-free); all are clipped to [lo, hi].
    random_walk=True makes the perturbation a random walk over the horizon (the cumulative sum
    of per-step noise of `noise_std`): smooth ramps of the motors, which is how the tendon
    actually moves a joint, instead of step-to-step jitter.
    """
    nominals = np.asarray(nominals, float)
    K, T, m = nominals.shape
    noise = rng.normal(0.0, noise_std, size=(K, per_config, T, m))
    if random_walk:
        noise = np.cumsum(noise, axis=2)
    if ramp_step > 0 and per_config > len(RAMP_DIRECTIONS):
        # Structured samples: each motor ramped at the servos' full speed, in the directions
        # that squeeze, release or roll the object (both fingers, one finger, opposite).
        ramps = (np.arange(1, T + 1)[:, None, None] * ramp_step * RAMP_DIRECTIONS[None]).transpose(1, 0, 2)
        noise[:, 1: 1 + len(RAMP_DIRECTIONS)] = ramps[None]
    noise[:, 0] = 0.0
    actions = np.clip(nominals[:, None] + noise, lo, hi)
    config_idx = np.repeat(np.arange(K), per_config)
    return config_idx, actions.reshape(K * per_config, T, m)


def limit_rate(actions, start, max_step: float) -> np.ndarray:
    """Clips each step of actions (n, T, m) to within max_step of the previous one, starting
    from `start` (m,): the sequences the servos' profile velocity can actually follow."""
    actions = np.asarray(actions, float).copy()
    if not np.isfinite(max_step):
        return actions
    prev = np.broadcast_to(np.asarray(start, float), actions[:, 0].shape)
    for t in range(actions.shape[1]):
        actions[:, t] = prev + np.clip(actions[:, t] - prev, -max_step, max_step)
        prev = actions[:, t]
    return actions


def weighted_average(actions, costs, config_idx, num_configs: int, lambda_: float):
    """Per-configuration MPPI average: returns (averaged (K, T, m), min cost (K,),
    weighted mean cost (K,)); configurations without samples get NaN."""
    actions = np.asarray(actions, float)
    costs = np.asarray(costs, float)
    config_idx = np.asarray(config_idx)
    K = num_configs
    avg = np.full((K,) + actions.shape[1:], np.nan)
    jmin = np.full(K, np.inf)
    jmean = np.full(K, np.nan)
    for k in range(K):
        sel = config_idx == k
        if not sel.any():
            continue
        j = costs[sel]
        w = np.exp(-(j - j.min()) / lambda_)
        w /= w.sum()
        avg[k] = np.tensordot(w, actions[sel], axes=1)
        jmin[k] = j.min()
        jmean[k] = w @ j
    return avg, jmin, jmean


def config_costs_from_samples(costs, config_idx, num_configs: int = NUM_CONFIGS) -> np.ndarray:
    """The fallback configuration cost: the minimum sample cost per configuration."""
    out = np.full(num_configs, np.inf)
    for k in range(num_configs):
        sel = np.asarray(config_idx) == k
        if sel.any():
            out[k] = np.min(np.asarray(costs)[sel])
    return out


def select_configuration(config_costs, current: int, switch_threshold: float,
                         set_aside: bool = False) -> int:
    """The hybrid selection rule. current < 0 means no decision yet (take the cheapest).
    set_aside=True (the controller's stall rule) takes the cheapest configuration other than
    `current`."""
    c = np.asarray(config_costs, float)
    if set_aside and current >= 0:
        c = c.copy()
        c[current] = np.inf
        return int(np.argmin(c))
    best = int(np.argmin(c))
    if current < 0 or not np.isfinite(c[current]):
        return best
    if c[best] <= (1.0 - switch_threshold) * c[current] and best != current:
        return best
    return int(current)


def shift(nominals, steps: int = 1) -> np.ndarray:
    """Warm start: drop the first `steps` actions of every sequence, repeat the last one."""
    nominals = np.asarray(nominals, float)
    T = nominals.shape[1]
    steps = min(max(0, int(steps)), T)
    if steps == 0:
        return nominals.copy()
    tail = np.repeat(nominals[:, -1:], steps, axis=1)
    return np.concatenate([nominals[:, steps:], tail], axis=1)


@dc.dataclass
class PlanResult:
    config: int  # chosen configuration
    sequence: np.ndarray  # (T, 2) its averaged motor sequence
    nominals: np.ndarray  # (K, T, 2) all averaged sequences (not yet shifted)
    config_costs: np.ndarray  # (K,) the costs the selection compared (MPPIParams.selection)
    sample_costs: np.ndarray  # (N,)
    predicted_xy: np.ndarray  # (K, T, 2) object (x, y) along each averaged rollout (NaN if none)
    samples_used: int  # samples rolled out (all of them unless a deadline cut the decision)


RolloutFn = Callable[[np.ndarray, np.ndarray], tuple]  # (config_idx, actions) -> (miss, xy)


class HybridMPPI:
    """One hybrid-MPPI decision given a batch rollout function (stateless; state is passed in).

    `rollout(config_idx (n,), actions (n, T, 2))` returns (not_in_contact (n, T),
    object_xy (n, T, 2)).
    """

    def __init__(self, params: MPPIParams, goal_xy):
        self.p = params
        self.goal = np.asarray(goal_xy, float)[:2]

    def initial_nominals(self, motors) -> np.ndarray:
        """Every configuration's sequence holds the given motor angles."""
        m = np.clip(np.asarray(motors, float), self.p.lo, self.p.hi)
        return np.tile(m, (self.p.num_configs, self.p.horizon, 1))

    def plan(self, nominals, current: int, rollout: RolloutFn, rng: np.random.Generator,
             start=None, set_aside: bool = False, deadline: float | None = None,
             chunks: int = 1, clock: Callable[[], float] = time.perf_counter) -> PlanResult:
        """One decision: `samples` rollouts, then the averaged sequences' rollouts (all 9 with
        selection "averages", whose costs choose the configuration; the chosen one's with
        "min_sample"), `MPPIParams.rollouts_per_decision` in all. `start` (2,): the motor
        command the new sequences follow on, from which they are rate-limited. set_aside: see
        select_configuration. deadline (a `clock()` value, s): roll the samples out in
        `chunks` batches and start no batch that would end after it (module docstring); None
        rolls every sample out in one batch."""
        p = self.p
        idx, acts = sample_sequences(nominals, p.per_config, p.noise_std, p.lo, p.hi, rng,
                                     p.random_walk,
                                     p.max_step if (p.ramp_samples and np.isfinite(p.max_step))
                                     else 0.0)
        if start is not None:
            acts = limit_rate(acts, start, p.max_step)
        if deadline is None or chunks <= 1:
            miss, xy = rollout(idx, acts)
        else:
            idx, acts, miss, xy = _rollout_until(idx, acts, rollout, p.per_config, chunks,
                                                 deadline, clock, p.num_configs)
        costs = trajectory_cost(miss, xy[:, -1], self.goal, p.c1, p.c2)
        avg, jmin, _ = weighted_average(acts, costs, idx, p.num_configs, p.lambda_)
        avg = np.clip(avg, p.lo, p.hi)
        pred = np.full((p.num_configs, p.horizon, 2), np.nan)
        if p.selection == "averages":
            ks = np.flatnonzero(np.all(np.isfinite(avg.reshape(p.num_configs, -1)), axis=1))
            amiss, axy = rollout(ks, avg[ks])
            config_costs = np.full(p.num_configs, np.inf)
            config_costs[ks] = trajectory_cost(amiss, axy[:, -1], self.goal, p.c1, p.c2)
            pred[ks] = axy
            k = select_configuration(config_costs, current, p.switch_threshold, set_aside)
        else:
            config_costs = jmin
            k = select_configuration(jmin, current, p.switch_threshold, set_aside)
            _, axy = rollout(np.array([k]), avg[k:k + 1])
            pred[k] = axy[0]
        return PlanResult(k, avg[k].copy(), avg, config_costs, costs, pred, len(idx))


def _rollout_until(idx, acts, rollout: RolloutFn, per_config: int, chunks: int,
                   deadline: float, clock, num_configs: int):
    """The samples (config-major, `per_config` each) rolled out in `chunks` batches of the
    same share of every configuration (sample j of each configuration in batch
    j * chunks // per_config), while the next batch, taking as long as the slowest so far plus
    the averages' share, would end by `deadline`. Returns the rolled-out (idx, acts, miss, xy)."""
    j = np.tile(np.arange(per_config), len(idx) // per_config)
    batch = j * min(chunks, per_config) // per_config
    done = np.zeros(len(idx), bool)
    miss = np.zeros(acts.shape[:2])
    xy = np.zeros(acts.shape[:2] + (2,))
    slowest = 0.0
    for b in range(int(batch.max()) + 1):
        sel = batch == b
        if b > 0 and clock() + slowest * (1.0 + num_configs / sel.sum()) > deadline:
            break
        t0 = clock()
        miss[sel], xy[sel] = rollout(idx[sel], acts[sel])
        slowest = max(slowest, clock() - t0)
        done |= sel
    return idx[done], acts[done], miss[done], xy[done]
