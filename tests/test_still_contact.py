"""The still-contact check (estimator.still_contact_mm, issue 14): while no joint moves, the
particles that left a finger the estimate touched get zero weight, so the estimate of a still
object that only one finger touches, and that no reading places, does not diffuse away from
that finger (the one-sided penetration check turns the motion noise into such a drift); a
finger that moves sets its flag again; 0 is the paper's filter to the bit."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import ScenarioError, load_scenario

BLIND = np.full(8, np.nan)  # every reading invalid: the readings say nothing


def _filter(gate_mm, after_s=0.0):
    """A 300-particle filter with the gate (and `still_contact_after_s`), and the preset grasp
    with the right finger opened by 0.4 rad at its base (the object then touches the left pad
    only, -2 mm deep, and is 54 mm from the right finger)."""
    s = load_scenario()
    s.estimator.still_contact_mm = gate_mm
    s.estimator.still_contact_after_s = after_s
    s.estimator.num_particles = 300
    q = preset_grasp(s)
    q[3] -= 0.4
    return ParticleFilterEstimator(s), q


def _still_blind(est, q, updates=150):
    """The filter state after one update at which every joint moved by 0.01 rad to q, then
    `updates` updates with the hand still at q, no expected displacement and no valid reading;
    also the state after that first update."""
    state = dc.replace(est.initial_state(), q_prev=q - 0.01)
    state = first = est.step(state, q, BLIND, displacement=np.zeros(3))
    for _ in range(updates):
        state = est.step(state, q, BLIND, displacement=np.zeros(3))
    return first, state


def _mean_gaps(est, state, q):
    return est._sensor.finger_clearance(state.mean[None, :2], est._sensor.hand_view(q))[0]


def test_the_estimate_stays_with_the_finger_that_touches_a_still_object():
    est, q = _filter(2.0)
    first, state = _still_blind(est, q)
    assert first.touching == (True, False)
    assert state.touching == (True, False)
    assert _mean_gaps(est, state, q)[0] <= 0.002
    assert state.reinits == 0 and state.off_contact > 0


def test_without_the_check_the_estimate_diffuses_away_from_the_finger():
    est, q = _filter(0.0)
    _, state = _still_blind(est, q)
    # 150 updates of 0.8 mm noise with a wall on one side: the mean walks off by several mm.
    assert _mean_gaps(est, state, q)[0] > 0.004
    assert state.touching == (False, False) and state.off_contact == 0


def test_with_a_delay_the_check_waits_until_the_hand_has_been_still_that_long():
    est, q = _filter(2.0, after_s=1.0)  # 30 updates at 30 Hz
    first, early = _still_blind(est, q, updates=28)
    assert early.still_updates == 28 and early.off_contact == 0
    late = est.step(est.step(early, q, BLIND, displacement=np.zeros(3)), q, BLIND,
                    displacement=np.zeros(3))
    assert late.still_updates == 30 and late.off_contact > 0
    _, state = _still_blind(est, q)
    assert _mean_gaps(est, state, q)[0] <= 0.002
    moved = est.step(state, q + 0.01, BLIND, displacement=np.zeros(3))
    assert moved.still_updates == 0


def test_a_finger_that_moves_sets_its_flag_again():
    est, q = _filter(2.0)
    first, _ = _still_blind(est, q, updates=0)
    opened = q.copy()
    opened[0] -= 0.4  # the left finger opens: it no longer touches the estimate
    after = est.step(first, opened, BLIND, displacement=np.zeros(3))
    assert after.touching == (False, False)
    assert after.off_contact == 0  # a moving hand is never checked
    held = q.copy()
    held[3] += 0.2  # only the right finger moves (toward the object, still 24 mm away)
    after = est.step(first, held, BLIND, displacement=np.zeros(3))
    assert after.touching == (True, False)


def test_a_check_that_would_leave_no_particle_is_not_applied():
    est, q = _filter(2.0)
    first, _ = _still_blind(est, q, updates=0)
    far = dc.replace(first, particles=first.particles + [0.03, 0.0])  # 30 mm off the pad
    after = est.step(far, q, BLIND, displacement=np.zeros(3))
    assert after.reinits == 0 and after.off_contact == 0


def test_the_penetration_count_is_the_penetration_checks_alone():
    est, q = _filter(2.0)
    paper, _ = _filter(0.0)
    first, _ = _still_blind(est, q, updates=0)
    half = first.particles.copy()
    half[::2, 0] += 0.01  # every other particle 10 mm off the pad: off contact, not penetrating
    state = dc.replace(first, particles=half)
    checked = est.step(state, q, BLIND, displacement=np.zeros(3))
    plain = paper.step(state, q, BLIND, displacement=np.zeros(3))
    assert checked.off_contact > 0
    assert checked.penetrating == plain.penetrating


def test_no_gate_is_the_paper_filter_to_the_bit():
    est, q = _filter(0.0)
    s = load_scenario()
    s.estimator.num_particles = 300
    paper = ParticleFilterEstimator(s)
    z = np.full(8, 60.0)
    a = b = dc.replace(est.initial_state(), q_prev=q - 0.01)
    for _ in range(5):
        a, b = est.step(a, q, z), paper.step(b, q, z)
    np.testing.assert_array_equal(a.particles, b.particles)
    np.testing.assert_array_equal(a.log_w, b.log_w)


@pytest.mark.parametrize("field, value", [("still_contact_mm", -1), ("still_contact_mm", 60),
                                          ("still_contact_after_s", -1)])
def test_a_value_outside_its_range_is_rejected(field, value):
    with pytest.raises(ScenarioError, match=rf"{field}.*{value}"):
        load_scenario(data=f"estimator: {{{field}: {value}}}")
