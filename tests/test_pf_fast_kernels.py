"""The filter's fast kernels (issue 14) against the dense ones they replaced
(drake_hand/experiments/pf_reference.py): the same numbers up to round-off, on random inputs and
on the filter's own states (a hold at the preset grasp, proximity and tactile, box objects);
the compiled resampling and rejection loops and the motion model's shared-start rollouts against
the numpy / sequential code they replaced, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.estimation.motion_model import ObjectMotionModel
from drake_hand.estimation.pf_core import (beam_log_likelihood, gather_jittered, reject_and_max,
                                           systematic_resample)
from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments import pf_reference as ref
from drake_hand.experiments.bench import GraspData
from drake_hand.geometry.raycast import ray_cylinder, ray_upright_cylinders
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import yaw_from_quaternion
from drake_hand.hand.plant import object_pose
from drake_hand.scenario import Box, load_scenario


@pytest.mark.parametrize("seed", range(4))
def test_likelihood_equals_dense(seed):
    rng = np.random.default_rng(seed)
    n, m = 300, 8
    sigma = rng.uniform(0.5, 10.0)
    z_meas = rng.uniform(0, 255, m)
    # Entries everywhere in [0, 255]: near 0 and near z_max (where Phi is evaluated) included.
    z_exp = np.where(rng.random((n, m)) < 0.2, 255.0, rng.uniform(0, 255, (n, m)))
    z_exp[:, 3] = rng.uniform(0, 3 * sigma, n)
    valid = rng.random(m) > 0.2
    want = ref.beam_log_likelihood_dense(z_meas, z_exp, sigma, 0.95, 0.05, 255.0, valid)
    got = beam_log_likelihood(z_meas, z_exp, sigma, 0.95, 0.05, 255.0, valid_mask=valid)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # Shared entries: beams 0-2 read the common value for every particle, beam 5 for some.
    common = rng.uniform(0, 255, m)
    distinct = np.ones((n, m), bool)
    distinct[:, :3] = False
    distinct[: n // 2, 5] = False
    z_sh = np.where(distinct, z_exp, common)
    want = ref.beam_log_likelihood_dense(z_meas, z_sh, sigma, 0.95, 0.05, 255.0, valid)
    got = beam_log_likelihood(z_meas, z_sh, sigma, 0.95, 0.05, 255.0, valid_mask=valid,
                              shared=(common, distinct))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_upright_cylinders_equal_ray_cylinder():
    rng = np.random.default_rng(3)
    o = rng.normal(0, 0.05, (8, 3))
    d = rng.normal(size=(8, 3))
    d[0] = [1.0, 0.0, 0.0]  # horizontal and vertical rays: the special cases
    d[1] = [0.0, 0.0, -1.0]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    x, y = rng.normal(0, 0.03, 500), rng.normal(0, 0.03, 500)
    p = np.stack([x, y, np.full(500, 0.01)], axis=1)[:, None]
    want = ray_cylinder(o[None], d[None], np.eye(3), p, 0.02, 0.06)
    got = ray_upright_cylinders(o, d, x, y, 0.01, 0.02, 0.06)
    assert np.isfinite(want).sum() > 100  # the test does see hits
    np.testing.assert_array_equal(np.isinf(got), np.isinf(want))
    np.testing.assert_allclose(got[np.isfinite(got)], want[np.isfinite(want)], atol=1e-15)


@pytest.mark.parametrize("shape,mode", [("cylinder", "proximity"), ("cylinder", "tactile"),
                                        ("box", "proximity"), ("cone", "proximity")])
def test_sensor_update_equals_dense(shape, mode):
    s = load_scenario()
    s.estimator.sensing = mode
    s.estimator.num_particles = 400
    if shape == "box":
        s.object.shape = Box()
        s.estimator.state = "xytheta"
    est = ParticleFilterEstimator(s, cone_half_angle_deg=12.5 if shape == "cone" else None)
    data = GraspData(s)
    q0 = preset_grasp(s)
    truth = np.array(list(s.object.initial_xy) + [s.object.initial_theta])
    rng = np.random.default_rng(0)
    state = est.initial_state()
    for k in range(12):
        q = q0 + 0.03 * np.sin(k / 3.0) * (q0 > 0.1)
        z = data.readings(q, truth, rng)
        view, view_ref = est._sensor.hand_view(q), ref.hand_view_dense(est._sensor, q)
        np.testing.assert_allclose(view.hand_hit, view_ref.hand_hit, atol=1e-14)
        np.testing.assert_allclose(view.origins, view_ref.origins, atol=1e-14)
        np.testing.assert_allclose(view.pad_centers, view_ref.pad_centers, atol=1e-14)
        np.testing.assert_allclose(est._sensor.expected_readings(state.particles, view),
                                   ref.expected_readings_dense(est._sensor, state.particles,
                                                               view), atol=1e-9)
        np.testing.assert_array_equal(est._sensor.penetrating(state.particles, view),
                                      ref.penetrating_dense(est._sensor, state.particles, view))
        fast = est.sensor_update(state, q, z, np.random.default_rng(k))
        dense = ref.sensor_update_dense(est, state, q, z, np.random.default_rng(k))
        np.testing.assert_allclose(fast.particles, dense.particles, atol=1e-12)
        np.testing.assert_allclose(fast.mean, dense.mean, atol=1e-12)
        np.testing.assert_allclose(fast.log_w, dense.log_w, rtol=1e-9, atol=1e-9)
        state = est.step(state, q, z)


@pytest.mark.parametrize("layout", ["C", "F", "1d"])
@pytest.mark.parametrize("masked", [False, True])
def test_likelihood_bit_for_bit(layout, masked):
    rng = np.random.default_rng(7)
    z_meas = rng.uniform(0, 255, 8)
    z_exp = np.where(rng.random((200, 8)) < 0.2, 255.0, rng.uniform(10, 200, (200, 8)))
    z_exp = {"C": z_exp, "F": np.asfortranarray(z_exp), "1d": z_exp[0]}[layout]
    valid = np.ones(8, bool) if masked else None
    np.testing.assert_array_equal(
        beam_log_likelihood(z_meas, z_exp, valid_mask=valid),
        ref.beam_log_likelihood_dense(z_meas, z_exp, valid_mask=valid))


def test_resampling_kernels_equal_numpy():
    rng = np.random.default_rng(11)
    for n in (1, 7, 500):
        w = rng.random(n) ** 6
        w[rng.random(n) < 0.3] = 0.0
        w[0] += 1e-3
        u = np.random.default_rng(n).random()
        c = np.cumsum(w)
        c /= c[-1]
        c[-1] = 1.0
        want = np.minimum(np.searchsorted(c, (u + np.arange(n)) / n, side="right"), n - 1)
        np.testing.assert_array_equal(systematic_resample(w, np.random.default_rng(n)), want)
    with pytest.raises(ValueError):
        systematic_resample(np.array([0.5, np.nan]), rng)
    particles, idx = rng.normal(size=(50, 3)), rng.integers(0, 50, 50)
    noise, std = rng.normal(size=(50, 3)), np.array([1e-4, 2e-4, 0.01])
    np.testing.assert_array_equal(gather_jittered(particles, idx, noise, std),
                                  particles[idx] + noise * std)


def test_reject_and_max():
    log_w = np.array([-1.0, -3.0, -0.5, -2.0])
    n, m = reject_and_max(log_w, np.array([False, False, True, False]))
    assert (n, m) == (1, -1.0) and log_w[2] == -np.inf
    keep = np.array([-1.0, -2.0])
    n, m = reject_and_max(keep, np.ones(2, bool))  # all rejected: the weights stay
    assert (n, m) == (2, -1.0) and np.all(np.isfinite(keep))
    assert np.isnan(reject_and_max(np.array([0.0, np.nan, 1.0]), np.zeros(3, bool))[1])


def _rollout_as_first_written(model, q_prev, q_now, xytheta, duration):
    """The motion model's rollout as first written: the context set joint by joint, one step
    after the other, each input fixed anew."""
    p, pc, h = model.plant, model.pc, model.handles
    model.context.SetTime(0.0)
    p.SetPositions(pc, np.zeros(p.num_positions()))
    p.SetVelocities(pc, np.zeros(p.num_velocities()))
    for j, v in zip(h.joints, q_prev):
        j.set_angle(pc, float(v))
    p.SetFreeBodyPose(pc, h.object_body, object_pose(model.scenario, xytheta[:2], xytheta[2]))

    def xyth():
        q = p.GetPositions(pc)[model._obj_q: model._obj_q + 7]
        return np.array([q[4], q[5], yaw_from_quaternion(*q[:4])])

    start = xyth()
    n = max(1, int(round(duration / model.time_step)))
    u = np.zeros(2 * model._nact)
    for k in range(1, n + 1):
        u[model._finger_slots] = q_prev + (q_now - q_prev) * (k / n)
        u[model._nact + model._finger_slots] = (q_now - q_prev) / (n * model.time_step)
        model._desired.FixValue(pc, u)
        pc.SetDiscreteState(p.EvalUniquePeriodicDiscreteUpdate(pc).value())
    d = xyth() - start
    d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
    return d


def test_motion_model_equals_sequential_rollouts():
    """Both rollouts' first steps from one start state, the start written directly: the same
    displacement to the bit as two rollouts set up and run one after the other."""
    s = load_scenario()
    model = ObjectMotionModel(s)
    q0 = preset_grasp(s)
    pose = np.array(list(s.object.initial_xy) + [0.3])
    for k in range(4):
        q_prev = q0 + 0.03 * np.sin(k) * (q0 > 0.1)
        q_now = q_prev + 0.01 * (-1) ** k * (q0 > 0.1)  # beyond the still threshold
        xyt = pose + [0.001 * k, -0.0005 * k, 0.0]
        want = (_rollout_as_first_written(model, q_prev, q_now, xyt, 1 / 30)
                - _rollout_as_first_written(model, q_prev, q_prev, xyt, 1 / 30))
        got = model.displacement(q_prev, q_now, xyt, 1 / 30)
        assert np.abs(want).max() > 1e-5  # the object does move
        np.testing.assert_array_equal(got, want)
