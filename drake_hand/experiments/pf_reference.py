"""The particle filter's sensor update as it was before the issue-14 speed-ups (dense kernels),
kept for `bench pf` (the speed-up is measured as a ratio against it in the same invocation) and
for the tests that check the fast kernels give the same numbers. Not used by the filter.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from scipy.special import ndtr

from drake_hand.estimation.pf_core import (
    effective_sample_size,
    systematic_resample,
    tactile_truncate,
    validate_readings,
)
from drake_hand.estimation.sensor_model import PENETRATION_TOLERANCE, HandView
from drake_hand.geometry.raycast import cast, ray_box, ray_cylinder
from drake_hand.hand.kinematics import PAD_RADIUS
from drake_hand.sensing.beams import cast_beams

_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)


def _logaddexp_scalar(a, b):
    if b == -np.inf:
        return a
    m = np.maximum(a, b)
    e = np.abs(a - b)
    np.negative(e, out=e)
    np.exp(e, out=e)
    np.log1p(e, out=e)
    e += m
    return e


def beam_log_likelihood_dense(z_meas, z_exp, sigma=5.0, w1=0.95, w2=0.05, z_max=255.0,
                              valid_mask=None):
    """The dense likelihood: every particle x beam entry evaluated."""
    z_meas = np.asarray(z_meas, dtype=float)
    z_exp = np.asarray(z_exp, dtype=float)
    if valid_mask is not None:
        valid_mask = np.asarray(valid_mask, dtype=bool)
        z_meas = z_meas[valid_mask]
        z_exp = z_exp[..., valid_mask]
    if z_meas.size == 0:
        return np.zeros(z_exp.shape[:-1])
    inv_s = 1.0 / sigma
    r = (z_meas - z_exp) * inv_s
    log_gauss = (np.log(w1) - np.log(sigma) - _LOG_SQRT_2PI) - 0.5 * r * r
    log_unif = np.log(w2 / z_max) if w2 > 0.0 else -np.inf
    log_mix = _logaddexp_scalar(log_gauss, log_unif)
    mass = ndtr((z_max - z_exp) * inv_s) - ndtr(-z_exp * inv_s)
    log_eta = -np.log(w1 * mass + w2)
    return np.sum(log_mix + log_eta, axis=-1)


def hand_view_dense(sensor, q6) -> HandView:
    """`BeamSensorModel.hand_view` with the hand's boxes cast one `ray_box` call for all."""
    p, ctx = sensor._plant, sensor._fk_context
    q = p.GetPositions(ctx)
    q[sensor._h.joint_q_index] = q6
    p.SetPositions(ctx, q)
    beams = sensor._beams
    o, d = beams.rays_from_plant(p, ctx)
    R, pos = beams.target_poses_from_plant(p, ctx)
    if sensor._use_cone:
        t_hand, _ = cast_beams(o, d, beams.targets, R, pos, beams.sensor_groups,
                               sensor._cone, sensor._cone_rays)
    else:
        t = np.full((len(beams.targets), o.shape[0]), np.inf)
        b, c = sensor._box_idx, sensor._cyl_idx
        if len(b):
            size = np.array([beams.targets[k].dims for k in b]).reshape(-1, 3).T[:, :, None]
            t[b] = ray_box(o[None], d[None], R[b][:, None], pos[b][:, None], size)
        if len(c):
            t[c] = ray_cylinder(o[None], d[None], R[c][:, None], pos[c][:, None],
                                sensor._cyl_r, sensor._cyl_l)
        for k in sensor._other_idx:
            t[k] = cast(o, d, [beams.targets[k]], [R[k]], [pos[k]])
        t[sensor._excluded] = np.inf
        t_hand = t.min(axis=0)
    pads = np.array([(p.EvalBodyPoseInWorld(ctx, body) @ c_tip)[:2]
                     for body, c_tip in zip(sensor._tip_bodies, sensor._pad_in_tip)])
    return HandView(o, d, t_hand, R, pos, pads)


def expected_readings_dense(sensor, particles, view):
    """z* (N, 8) [mm]: the object cast for every particle and every beam."""
    o, d, t_hand = view.origins, view.directions, view.hand_hit
    R, p = sensor.object_poses(particles)
    if sensor._use_cone:
        t, _ = cast_beams(o[None], d[None], [sensor._obj_target], [R[..., None, :, :]],
                          [p[..., None, :]], np.full(o.shape[0], -999), sensor._cone,
                          sensor._cone_rays)
    else:
        t = cast(o[None], d[None], [sensor._obj_target], [R], [p])
    np.minimum(t, t_hand, out=t)
    z = t * 1000.0
    z[~(z <= sensor._no_target_beyond)] = sensor._z_max
    np.maximum(z, sensor._min_range, out=z)
    return z


def penetrating_dense(sensor, particles, view):
    """(N,) bool: every particle tested against every pad and link."""
    xy = particles[:, :2]
    tol = PENETRATION_TOLERANCE
    bad = np.zeros(xy.shape[0], bool)
    R, pos = view.target_rotations, view.target_positions
    r_pad = sensor._radius + PAD_RADIUS - tol
    for c in view.pad_centers:
        dx = xy[:, 0] - c[0]
        dy = xy[:, 1] - c[1]
        bad |= dx * dx + dy * dy < r_pad * r_pad
    r_link = sensor._radius - tol
    if r_link > 0:
        for k, half in zip(sensor._link_idx, sensor._link_half):
            Rk = R[k][:2, :2]
            w = xy - pos[k][:2]
            u = np.abs(w @ Rk)
            ex = np.maximum(u[:, 0] - half[0], 0.0)
            ey = np.maximum(u[:, 1] - half[1], 0.0)
            bad |= ex * ex + ey * ey < r_link * r_link
    return bad


def sensor_update_dense(est, s, q6, z_raw, rng, *, particles=None, log_w=None):
    """`ParticleFilterEstimator.sensor_update` with the dense kernels (same logic)."""
    cfg = est._cfg
    particles = s.particles if particles is None else particles
    log_w = s.log_w if log_w is None else log_w
    z, valid, n_rej = validate_readings(np.asarray(z_raw, float).reshape(-1), cfg.z_max_mm)
    q6 = np.asarray(q6, float)
    view = hand_view_dense(est._sensor, q6)
    z_exp = expected_readings_dense(est._sensor, particles, view)
    if est.mode == "tactile":
        z = tactile_truncate(z, cfg.d_tact_max_mm)
        z_exp = tactile_truncate(z_exp, cfg.d_tact_max_mm)
    new_log_w = log_w + beam_log_likelihood_dense(z, z_exp, cfg.sigma_mm, cfg.w1, cfg.w2,
                                                  cfg.z_max_mm, valid_mask=valid)
    if cfg.reject_penetrating:
        pen = penetrating_dense(est._sensor, particles, view)
        if np.count_nonzero(pen) < len(pen):
            new_log_w[pen] = -np.inf
    m = np.max(new_log_w)
    w = np.exp(new_log_w - m)
    w /= w.sum()
    ess = effective_sample_size(w)
    mean, cov = est._moments(particles, w)
    if ess < cfg.resample_ess_fraction * est.N:
        idx = systematic_resample(w, rng)
        particles = particles[idx]
        if np.any(est._rough_std > 0):
            particles = particles + rng.normal(size=particles.shape) * est._rough_std
        new_log_w = np.full(est.N, -np.log(est.N))
    else:
        with np.errstate(divide="ignore"):
            new_log_w = np.log(w)
    return dc.replace(s, particles=particles, log_w=new_log_w, mean=mean, cov=cov, ess=ess)
