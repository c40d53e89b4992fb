"""The still-hand noise (estimator.still_noise_scale, issue 14): at an update where no finger
joint moved, the motion noise shrinks by the scale, so a cloud that no beam sees does not
diffuse away from a hand that holds still; a moving hand keeps the full noise, and 1 is the
paper's filter to the bit."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.scenario import ScenarioError, load_scenario

FIELD = "still_noise_scale"


def test_noise_shrinks_only_while_the_hand_is_still(noise_filter):
    est, state, q = noise_filter(FIELD, 0.1)
    paper = noise_filter(FIELD, 1.0)[0]
    zero = np.zeros(3)
    still = est.predict(state, q, np.random.default_rng(4), displacement=zero)[0]
    free = paper.predict(state, q, np.random.default_rng(4), displacement=zero)[0]
    np.testing.assert_allclose(still - state.particles, 0.1 * (free - state.particles),
                               rtol=1e-12, atol=1e-15)
    # A joint that moved by more than 1.5 encoder counts: the paper's noise, to the bit.
    moved = q + np.r_[0.01, np.zeros(5)]
    assert not est.hand_still(state, moved) and est.hand_still(state, q)
    np.testing.assert_array_equal(
        est.predict(state, moved, np.random.default_rng(4), displacement=zero)[0],
        paper.predict(state, moved, np.random.default_rng(4), displacement=zero)[0])
    # Before the first measurement there is no previous joint reading: never "still".
    fresh = dc.replace(state, q_prev=np.full(6, np.nan))
    assert not est.hand_still(fresh, q)


def test_a_still_hand_lets_the_cloud_spread_a_tenth_as_fast(still_spread):
    spreads = [still_spread(FIELD, scale) for scale in (1.0, 0.1)]
    assert spreads[0] == pytest.approx(0.0008 * 10, rel=0.15)  # sqrt(100) updates of 0.8 mm
    assert spreads[1] == pytest.approx(0.1 * spreads[0], rel=1e-9)


def test_bad_scale_rejected():
    with pytest.raises(ScenarioError, match="still_noise_scale"):
        load_scenario(data="estimator: {still_noise_scale: 1.5}")
