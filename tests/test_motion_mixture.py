"""The mixture motion model (estimator.motion_mixture, issue 14): a held object must not drift
with the predicted displacement, a pushed one must still be followed, and "none" stays the
paper's filter."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.bench import GraspData
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import ScenarioError, load_scenario


def _filter(mixture, sensing="tactile"):
    s = load_scenario()
    s.estimator.sensing = sensing
    s.estimator.motion_mixture = mixture
    s.estimator.num_particles = 500
    return s, ParticleFilterEstimator(s), GraspData(s), preset_grasp(s)


def _run(mixture, true_step, predicted_step, steps=30, sensing="tactile"):
    """Settles at the preset grasp, then `steps` updates in which the object moves by
    `true_step` while the motion model predicts `predicted_step` (m per update, (dx, dy))."""
    s, est, data, q = _filter(mixture, sensing)
    truth = np.array(list(s.object.initial_xy) + [s.object.initial_theta])
    rng = np.random.default_rng(0)
    state = est.initial_state()
    for _ in range(10):
        state = est.step(state, q, data.readings(q, truth, rng))
    for _ in range(steps):
        truth = truth + np.array([*true_step, 0.0])
        state = est.step(state, q, data.readings(q, truth, rng),
                         displacement=np.array([*predicted_step, 0.0]))
    return np.linalg.norm(state.mean[:2] - truth[:2]), state


def test_held_object_does_not_drift():
    # The fingers "push" 1.5 mm per update (45 mm in all) while friction holds the object.
    err_paper, _ = _run("none", (0.0, 0.0), (0.0015, 0.0))
    err_mix, state = _run("adaptive", (0.0, 0.0), (0.0015, 0.0))
    assert err_paper > 0.003  # the paper's model runs ahead of the held object
    assert err_mix < 0.002
    assert state.stay_share == pytest.approx(0.9)  # "it did not move" won, up to the bound
    assert state.stay_weight > 0.5


def test_pushed_object_is_followed():
    # The object moves as predicted, 1 mm per update toward the palm (10 mm in all; the hand
    # stands still, so this is the one direction in which the object does not enter a finger).
    step = (0.0, -0.001)
    err_paper, _ = _run("none", step, step, steps=10, sensing="proximity")
    err_mix, state = _run("adaptive", step, step, steps=10, sensing="proximity")
    assert err_mix < 0.0025 and err_mix < err_paper + 0.0005
    assert state.stay_share < 0.3  # the particles that stayed explained the readings worse


def test_none_is_the_papers_filter():
    # No extra random draws, no share: "none" gives the numbers of a filter without the option.
    _, est, data, q = _filter("none")
    state = est.initial_state()
    moved, disp, stayed = est.predict(state, q, np.random.default_rng(3),
                                      displacement=np.array([0.001, 0.0, 0.0]))
    rng = np.random.default_rng(3)
    want = state.particles + np.array([0.001, 0.0]) + rng.normal(size=state.particles.shape) \
        * np.asarray(est._cfg.motion_noise_std)[:2]
    assert stayed is None and state.stay_share == 0.0
    np.testing.assert_array_equal(moved, want)


def test_bad_mixture_rejected():
    with pytest.raises(ScenarioError, match="motion_mixture"):
        load_scenario(data="estimator: {motion_mixture: sometimes}")
    with pytest.raises(ScenarioError, match="stay_share"):
        load_scenario(data="estimator: {stay_share: 0.95, stay_share_bounds: [0.1, 0.9]}")
