"""The contact gate (estimator.motion_contact_gate_mm, issue 14): while the fingers touch the
estimated object, particles that no finger touches take neither the motion model's displacement
nor its noise, so a cloud that no beam sees cannot diffuse or be carried away from the fingers;
0 is the paper's filter, and the gap it rests on is the planar geometry."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import PAD_RADIUS
from drake_hand.scenario import ScenarioError, load_scenario

GATE_MM = 5.0


def _filter(gate_mm, data=""):
    s = load_scenario(data=data or None)
    s.estimator.motion_contact_gate_mm = gate_mm
    s.estimator.num_particles = 400
    return s, ParticleFilterEstimator(s), preset_grasp(s)


def _spread_state(est, s, spread=0.04):
    """The initial state with its particles spread uniformly over +-spread (m) about the
    object's start: some on the fingers, some far from them."""
    state = est.initial_state()
    rng = np.random.default_rng(5)
    p = state.particles.copy()
    p[:, :2] = np.asarray(s.object.initial_xy) + rng.uniform(-spread, spread, (len(p), 2))
    return dc.replace(state, particles=p)


def _brute_force_gap(sensor, xy, view):
    """The same gap from first principles: pads as circles, finger links as boxes in their
    frames."""
    r = sensor._reach
    gaps = [np.linalg.norm(xy[:, None, :] - view.pad_centers[None], axis=2).min(axis=1)
            - r - PAD_RADIUS]
    fingers = sensor._finger_links  # the palm's boxes are not fingers
    for k, half in zip(sensor._link_idx[fingers], sensor._link_half[fingers]):
        R, pos = view.target_rotations[k], view.target_positions[k]
        local = (xy - pos[:2]) @ R[:2, :2]  # the point in the link's frame (planar part)
        outside = np.maximum(np.abs(local) - half, 0.0)
        gaps.append(np.linalg.norm(outside, axis=1) - r)
    return np.min(gaps, axis=0)


@pytest.mark.parametrize("shape", ["", "object: {shape: !Box {size: [0.07, 0.05, 0.14]}}"])
def test_clearance_is_the_planar_gap_to_pads_and_links(shape):
    s, est, q = _filter(GATE_MM, shape)
    view = est._sensor.hand_view(q)
    xy = np.asarray(s.object.initial_xy) + np.random.default_rng(1).uniform(-0.08, 0.08, (500, 2))
    got = est._sensor.clearance(xy, view)
    np.testing.assert_allclose(got, _brute_force_gap(est._sensor, xy, view), atol=1e-12)
    assert (got < 0).any() and (got > 0.02).any()
    # A box counts by its half-diagonal: never farther from a finger than the box really is.
    if shape:
        assert est._sensor._reach == pytest.approx(0.5 * np.hypot(0.07, 0.05))
    # Closed form at a pad: a particle straight out from the left pad's centre, away from
    # the right one, at footprint + pad radius + 3 mm, is 3 mm clear of that pad.
    c, other = view.pad_centers
    u = (c - other) / np.linalg.norm(c - other)
    p = c + u * (est._sensor._reach + PAD_RADIUS + 0.003)
    pads_only = np.linalg.norm(p - view.pad_centers, axis=1).min() - est._sensor._reach - PAD_RADIUS
    assert pads_only == pytest.approx(0.003)
    assert est._sensor.clearance(p[None], view)[0] <= 0.003 + 1e-12


def test_untouched_particles_keep_their_place_to_the_bit():
    s, est, q = _filter(GATE_MM)
    state = _spread_state(est, s)
    d = np.array([0.002, 0.0, 0.0])
    moved, _, _ = est.predict(state, q, np.random.default_rng(3), displacement=d)
    gap = est._sensor.clearance(state.particles, est._sensor.hand_view(q))
    held = gap > GATE_MM * 1e-3
    assert 0 < held.sum() < len(held)
    np.testing.assert_array_equal(moved[held], state.particles[held])
    # The touched ones move as in the paper's filter (same draws: the gate takes none).
    _, paper, _ = _filter(0.0)
    want, _, _ = paper.predict(state, q, np.random.default_rng(3), displacement=d)
    np.testing.assert_array_equal(moved[~held], want[~held])
    # Many updates of noise alone: the untouched particles still have not moved, while the
    # paper's diffuse (0.8 mm per update: about 11 mm after 200).
    gated, free = state, state
    for k in range(200):
        gated = dc.replace(gated, particles=est.predict(gated, q, np.random.default_rng(k),
                                                        displacement=np.zeros(3))[0])
        free = dc.replace(free, particles=paper.predict(free, q, np.random.default_rng(k),
                                                        displacement=np.zeros(3))[0])
    far = gap > 0.02  # never reached by the touched particles' diffusion in this test
    np.testing.assert_array_equal(gated.particles[far], state.particles[far])
    assert np.median(np.linalg.norm(free.particles[far] - state.particles[far], axis=1)) > 0.005


def test_no_particle_is_held_while_the_fingers_do_not_touch_the_estimate():
    # The approach: fingers open (all joints at zero), far from the estimated object.
    s, est, _ = _filter(GATE_MM)
    q_open = np.zeros(6)
    state = _spread_state(est, s, spread=0.005)
    assert est._sensor.clearance(state.mean[None, :2], est._sensor.hand_view(q_open))[0] > 0.005
    assert not est.untouched(state, q_open).any()
    _, paper, _ = _filter(0.0)
    d = np.array([0.001, 0.0, 0.0])
    np.testing.assert_array_equal(
        est.predict(state, q_open, np.random.default_rng(2), displacement=d)[0],
        paper.predict(state, q_open, np.random.default_rng(2), displacement=d)[0])


def test_bad_gate_rejected():
    with pytest.raises(ScenarioError, match="motion_contact_gate_mm"):
        load_scenario(data="estimator: {motion_contact_gate_mm: -1.0}")
    with pytest.raises(ScenarioError, match="motion_contact_gate_mm"):
        load_scenario(data="estimator: {motion_contact_gate_mm: 80.0}")
