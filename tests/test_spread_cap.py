"""The motion noise's spread cap (estimator.motion_spread_cap_mm, issue 14): after the
displacement and the noise the particles are drawn toward their weighted mean, so that the noise
alone widens a cloud at most to the cap and leaves a wider one as wide as it was; the mean is
kept, and 0 is the paper's filter to the bit."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.scenario import ScenarioError, load_scenario

FIELD = "motion_spread_cap_mm"


def _spread_after(still_updates, est, state, q, start_std_m, updates=100):
    """(x spread, y spread, x mean) (m) of a cloud of `start_std_m` about the state's mean
    after `updates` motion updates with no expected displacement."""
    rng = np.random.default_rng(11)
    centre = state.particles.mean(axis=0)
    state = dc.replace(state, particles=centre + rng.normal(size=state.particles.shape)
                       * start_std_m)
    state = still_updates(est, state, q, updates)
    return (*state.particles.std(axis=0), state.particles[:, 0].mean() - centre[0])


def test_a_narrow_still_cloud_grows_to_the_cap_and_stops(noise_filter, still_updates):
    capped = _spread_after(still_updates, *noise_filter(FIELD, 2.0), start_std_m=0.0005)
    paper = _spread_after(still_updates, *noise_filter(FIELD, 0.0), start_std_m=0.0005)
    # 100 updates of 0.8 mm: the paper's cloud grows to about sqrt(0.5**2 + 100 * 0.8**2) mm.
    assert paper[0] == pytest.approx(np.hypot(0.0005, 0.008), rel=0.15)
    for spread in capped[:2]:
        assert spread == pytest.approx(0.002, rel=0.1)
    # The mean wanders as the paper's does: 0.8 mm / sqrt(300) per update, 0.46 mm sd here.
    assert abs(capped[2]) < 0.0015


def test_a_cloud_wider_than_the_cap_keeps_its_spread(noise_filter, still_updates):
    capped = _spread_after(still_updates, *noise_filter(FIELD, 2.0), start_std_m=0.005)
    for spread in capped[:2]:
        assert spread == pytest.approx(0.005, rel=0.1)


def test_the_cap_keeps_the_weighted_mean_and_the_angle():
    s = load_scenario()
    s.estimator.state = "xytheta"
    s.estimator.motion_spread_cap_mm = 2.0
    s.estimator.num_particles = 300
    est = ParticleFilterEstimator(s)
    rng = np.random.default_rng(3)
    state = est.initial_state()
    state = dc.replace(state, log_w=np.log(rng.random(len(state.log_w))),
                       particles=state.particles * [0.1, 0.1, 1.0])  # 0.5 mm in x and y
    moved = state.particles + rng.normal(size=state.particles.shape) * [0.004, 0.004, 0.02]
    out = est.capped_spread(state, moved)
    w = np.exp(state.log_w) / np.exp(state.log_w).sum()
    np.testing.assert_allclose(w @ out, w @ moved, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(out[:, 2], moved[:, 2])
    np.testing.assert_allclose(np.sqrt(w @ (out - w @ out)[:, :2] ** 2), 0.002, rtol=1e-9)


def test_no_cap_is_the_paper_filter_to_the_bit(assert_paper_motion):
    assert_paper_motion(FIELD, 0.0)


def test_a_negative_cap_is_rejected():
    with pytest.raises(ScenarioError, match=r"motion_spread_cap_mm.*-1"):
        load_scenario(data="estimator: {motion_spread_cap_mm: -1}")
