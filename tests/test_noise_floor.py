"""The displacement-keyed motion noise (estimator.motion_noise_floor, issue 14): the noise is the
floor's share of the paper's when the motion model moves the object by nothing, rises linearly
with the expected displacement and is the paper's from one noise step (0.8 mm per update) up;
1 is the paper's filter to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.scenario import ScenarioError, load_scenario

FIELD = "motion_noise_floor"


@pytest.mark.parametrize("d_mm, share", [(0.0, 0.25), (0.4, 0.625), (0.8, 1.0), (3.0, 1.0)])
def test_noise_grows_with_the_expected_displacement(noise_filter, d_mm, share):
    est, state, q = noise_filter(FIELD, 0.25)
    paper = noise_filter(FIELD, 1.0)[0]
    # The displacement along a diagonal: its planar length is what counts.
    disp = np.array([d_mm * 0.6, d_mm * 0.8, 0.0]) * 1e-3
    assert est.noise_share(disp) == pytest.approx(share)
    moved = est.predict(state, q, np.random.default_rng(4), displacement=disp)[0]
    free = paper.predict(state, q, np.random.default_rng(4), displacement=disp)[0]
    np.testing.assert_allclose(moved - state.particles - disp[:2],
                               share * (free - state.particles - disp[:2]),
                               rtol=1e-9, atol=1e-15)


def test_the_paper_noise_is_unchanged_to_the_bit(assert_paper_motion):
    assert_paper_motion(FIELD, 1.0)


def test_a_still_object_cloud_spreads_at_the_floor_share(still_spread):
    spreads = [still_spread(FIELD, floor) for floor in (1.0, 0.25)]
    assert spreads[0] == pytest.approx(0.0008 * 10, rel=0.15)  # sqrt(100) updates of 0.8 mm
    assert spreads[1] == pytest.approx(0.25 * spreads[0], rel=1e-9)


@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_bad_floor_rejected(value):
    with pytest.raises(ScenarioError, match=f"motion_noise_floor.*{value}"):
        load_scenario(data=f"estimator: {{motion_noise_floor: {value}}}")
