"""Particle-filter math (paper Sec. III-C, IV-A/B): beam sensor model, resampling, moments.

numpy / scipy, with the likelihood's per-entry arithmetic in numba-compiled loops; no Drake.
Ranges are in mm (the VL6180X's unit, 0..255); particle states are object positions in W [m] (optionally with a yaw angle [rad] as third column).
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.special import ndtr

from drake_hand.geometry.raycast import NJIT
from drake_hand.sensing.vl6180x import tactile_truncate  # noqa: F401  (one implementation)

__all__ = [
    "beam_log_likelihood",
    "effective_sample_size",
    "gather_jittered",
    "normalize_log_weights",
    "reject_and_max",
    "systematic_resample",
    "tactile_truncate",
    "validate_readings",
    "weighted_mean_cov",
]

_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)


def beam_log_likelihood(
    z_meas,
    z_exp,
    sigma: float = 5.0,
    w1: float = 0.95,
    w2: float = 0.05,
    z_max: float = 255.0,
    valid_mask=None,
    shared=None,
) -> np.ndarray:
    """log p(z | x_i) = sum_j log(eta_ij (w1 N(z_j; z*_ij, sigma^2) + w2 U(z_j; 0, z_max))).

    z_meas (M,) measured ranges [mm]; z_exp (N, M) (or (M,)) expected ranges [mm] per
    particle (a miss should be passed as the device's no-target value, e.g. z_max; +inf is
    tolerated and reduces that beam to the uniform term). sigma [mm]. valid_mask (M,) bool:
    False beams are skipped (contribute 0). Returns (N,) log-likelihoods (finite for finite
    inputs).

    shared: optional (z_common (M,), distinct (N, M) bool), a promise that z_exp[i, j] ==
    z_common[j] wherever distinct[i, j] is False (e.g. beams that end on the hand, not the
    object, read the same for every particle). Those entries are then evaluated once per beam
    instead of once per particle; the result is the same.

    eta normalises the mixture over the sensor's range [0, z_max]:
    eta_ij = 1 / (w1 * P_ij + w2), where P_ij = Phi((z_max - z*)/sigma) - Phi(-z*/sigma) is
    the Gaussian's mass inside [0, z_max] (the uniform has mass 1 there). The two mixture
    terms are combined with log-sum-exp, so far-off beams never underflow.
    """
    z_meas = np.asarray(z_meas, dtype=float)
    z_exp = np.asarray(z_exp, dtype=float)
    if z_exp.shape[-1] != z_meas.shape[-1]:
        raise ValueError(f"z_exp {z_exp.shape} does not match z_meas {z_meas.shape}")
    if z_exp.ndim not in (1, 2):
        raise ValueError(f"z_exp must be (M,) or (N, M), got {z_exp.shape}")
    if shared is not None:
        z_common, distinct = np.asarray(shared[0], float), np.asarray(shared[1], bool)
    # The summation order of the first version's np.sum(axis=-1), see _terms_sum.
    rows = z_exp.ndim == 1 or (valid_mask is None and z_exp.flags.c_contiguous)
    m_all = z_meas.shape[0]
    if valid_mask is None:
        beams = _ALL_BEAMS[:m_all] if m_all <= len(_ALL_BEAMS) else np.arange(m_all)
    else:
        beams = np.flatnonzero(np.asarray(valid_mask, dtype=bool))
    out_shape = z_exp.shape[:-1]
    m = beams.shape[0]
    if m == 0:
        return np.zeros(out_shape)
    # Beam-major (M, N) views (the filter's arrays are stored that way already, see
    # BeamSensorModel.expected_readings).
    z_t = z_exp.reshape(-1, m_all).T
    if shared is None:
        z_common, distinct_t = z_meas, _ALL_DISTINCT
    else:
        distinct_t = distinct.reshape(-1, m_all).T
    mode = 2 if (rows and m > 8) else (1 if rows and m == 8 else 0)
    out = _log_terms(z_meas, z_t, beams, z_common, distinct_t, shared is not None,
                     float(sigma), float(w1), float(w2), float(z_max), mode)
    if mode == 2:
        return np.ascontiguousarray(out.T).sum(axis=-1).reshape(out_shape)
    return out[0].reshape(out_shape)


_ALL_BEAMS = np.arange(64)
_ALL_DISTINCT = np.ones((1, 1), bool)  # placeholder `distinct` when nothing is shared

# Phi(x) rounds to exactly 1.0 for x >= _NDTR_ONE, and Phi(x) for x <= -_NDTR_ONE is below half
# a unit in the last place of any mass in [0.5, 1] (so subtracting it changes nothing): the
# likelihood skips those evaluations (a third of the update's time) with the same result.
_NDTR_ONE = 8.5
assert ndtr(_NDTR_ONE) == 1.0 and ndtr(-_NDTR_ONE) < 0.25 * np.spacing(0.5)


def _log_terms(z_meas, z_t, beams, z_common, distinct_t, use_shared, sigma, w1, w2, z_max,
               mode):
    """log(eta (w1 N(z; z*, sigma^2) + w2 / z_max)) of the beams `beams` (rows of z_t (M, N))
    for every particle, summed over the beams (`_terms_sum`'s mode 0, 1: (1, N)) or not
    (mode 2: (len(beams), N)).

    The formula of the module's first version, operation for operation (the same numbers to
    the last bit). The arithmetic runs in compiled loops (`_terms_prepare`, `_terms_mass`,
    `_terms_sum`) over the entries that need it: with `use_shared`, the per-particle
    entries (distinct_t) and one common entry per beam; Phi only where it is not exactly 1
    (or negligible). The transcendental functions (exp, log1p, log, Phi) run as numpy /
    scipy calls on the packed entries, so that their results are numpy's and scipy's
    (numpy's SIMD exp and log differ from the C library's in the last bit)."""
    inv_s = 1.0 / sigma
    c_gauss = np.log(w1) - np.log(sigma) - _LOG_SQRT_2PI
    log_unif = float(np.log(w2 / z_max)) if w2 > 0.0 else -np.inf
    e, mx, n_max, n_zero, max_at, max_arg, zero_at, zero_arg = _terms_prepare(
        z_meas, z_t, beams, z_common, distinct_t, use_shared, inv_s, float(c_gauss), log_unif,
        z_max - _NDTR_ONE * sigma, _NDTR_ONE * sigma, z_max)
    if log_unif != -np.inf:  # log(exp(a) + exp(b)) = max(a, b) + log1p(exp(-|a - b|))
        np.exp(e, out=e)
        np.log1p(e, out=e)
    mass = _terms_mass(e.shape[0], max_at[:n_max], ndtr(max_arg[:n_max]), zero_at[:n_zero],
                       ndtr(zero_arg[:n_zero]), w1, w2)
    np.log(mass, out=mass)
    return _terms_sum(e, mx, mass, log_unif != -np.inf, z_t.shape[1], beams, distinct_t,
                      use_shared, mode)


@numba.njit(**NJIT)
def _terms_prepare(z_meas, z_t, beams, z_common, distinct_t, use_shared, inv_s, c_gauss,
                   log_unif, near_max, near_zero, z_max):
    """Packs the entries to evaluate (per beam j in `beams`: with use_shared, the common one,
    then the distinct particles' entries) and computes their log-Gaussian's mixing arguments:
    e = -|log_gauss - log_unif| (log_gauss itself when log_unif is -inf), mx = the max, and
    the packed arguments of Phi."""
    m, n = beams.shape[0], z_t.shape[1]
    cap = m * n + m
    e = np.empty(cap)
    mx = np.empty(cap)
    max_at = np.empty(cap, np.int64)
    max_arg = np.empty(cap)
    zero_at = np.empty(cap, np.int64)
    zero_arg = np.empty(cap)
    p = 0
    n_max = 0
    n_zero = 0
    for jj in range(m):
        j = beams[jj]
        zj = z_meas[j]
        for i in range(-1, n):
            if i < 0:
                if not use_shared:
                    continue
                zx = z_common[j]
            else:
                if use_shared and not distinct_t[j, i]:
                    continue
                zx = z_t[j, i]
            r = (zj - zx) * inv_s
            g = 0.5 * r
            g = g * r
            lg = c_gauss - g
            if log_unif == -np.inf:
                e[p] = lg
                mx[p] = 0.0
            else:
                mx[p] = lg if (lg >= log_unif or lg != lg) else log_unif
                e[p] = -abs(lg - log_unif)
            # Phi((z_max - z*)/sigma) where it is not exactly 1, Phi(-z*/sigma) where it is not
            # negligible (elsewhere they change nothing, see _NDTR_ONE).
            if zx > near_max:
                max_at[n_max] = p
                max_arg[n_max] = (z_max - zx) * inv_s
                n_max += 1
            if zx < near_zero:
                zero_at[n_zero] = p
                zero_arg[n_zero] = -zx * inv_s
                n_zero += 1
            p += 1
    return e[:p], mx[:p], n_max, n_zero, max_at, max_arg, zero_at, zero_arg


@numba.njit(**NJIT)
def _terms_mass(p, max_at, phi_max, zero_at, phi_zero, w1, w2):
    """w1 * (Gaussian mass in [0, z_max]) + w2 for the p packed entries."""
    mass = np.ones(p)
    for k in range(max_at.shape[0]):
        mass[max_at[k]] = phi_max[k]
    for k in range(zero_at.shape[0]):
        mass[zero_at[k]] -= phi_zero[k]
    for k in range(p):
        mass[k] = mass[k] * w1 + w2
    return mass


@numba.njit(**NJIT)
def _terms_sum(e, mx, log_mass, mixed, n, beams, distinct_t, use_shared, mode):
    """The terms of the packed entries (log1p part e, max mx, log of the mass), summed over
    the beams per particle in the order of the first version's np.sum(axis=-1), so the result
    is the same to the last bit: numpy adds a contiguous row of 8 pairwise (mode 1, a tree),
    of fewer than 8, or a row with strides (after a beam mask, or a beam-major input), in
    sequence (mode 0). Mode 2 returns the (len(beams), N) terms unsummed."""
    m = beams.shape[0]
    terms = np.empty((m if mode != 0 else 1, n))
    out = terms[0]
    p = 0
    for jj in range(m):
        j = beams[jj]
        row = terms[jj] if mode != 0 else out
        if use_shared:  # the beam's common entry comes first
            v = e[p] + mx[p] if mixed else e[p]
            common = v - log_mass[p]
            p += 1
        for i in range(n):
            if use_shared and not distinct_t[j, i]:
                t = common
            else:
                v = e[p] + mx[p] if mixed else e[p]
                t = v - log_mass[p]
                p += 1
            if mode != 0 or jj == 0:
                row[i] = t
            else:
                row[i] += t
    if mode == 1:
        for i in range(n):
            t0, t1, t2, t3 = terms[0, i], terms[1, i], terms[2, i], terms[3, i]
            t4, t5, t6, t7 = terms[4, i], terms[5, i], terms[6, i], terms[7, i]
            out[i] = ((t0 + t1) + (t2 + t3)) + ((t4 + t5) + (t6 + t7))
        return terms[:1]
    return terms


def validate_readings(z, z_max: float = 255.0):
    """Reject NaN, inf, negative or > z_max [mm] readings.

    Returns (z_clean, valid, n_rejected): z_clean is a float copy with rejected entries set
    to z_max (so downstream arithmetic stays finite; pass `valid` to skip them), valid is a
    bool mask of the same shape.
    """
    z = np.array(z, dtype=float)
    valid = np.empty(z.shape, bool)
    n_rejected = _validate(z.reshape(-1), valid.reshape(-1), float(z_max))
    return z, valid, n_rejected


@numba.njit(**NJIT)
def _validate(z, valid, z_max):
    n = 0
    for i in range(z.shape[0]):
        ok = z[i] >= 0.0 and z[i] <= z_max  # False for NaN; inf > z_max
        valid[i] = ok
        if not ok:
            z[i] = z_max
            n += 1
    return n


@numba.njit(**NJIT)
def gather_jittered(particles, idx, noise, std):
    """particles[idx] + noise * std (particles (N, D), idx (N,), noise (N, D), std (D,)), as
    numpy computes it (the product rounded, then the sum), in one pass."""
    n, dim = idx.shape[0], particles.shape[1]
    out = np.empty((n, dim))
    for i in range(n):
        for k in range(dim):
            out[i, k] = particles[idx[i], k] + noise[i, k] * std[k]
    return out


@numba.njit(**NJIT)
def reject_and_max(log_w, reject):
    """Sets log_w[reject] = -inf unless that would reject every entry; returns (the number of
    rejected entries, max(log_w) afterwards (NaN if any entry is NaN, as np.max))."""
    n = log_w.shape[0]
    n_rej = 0
    for i in range(n):
        if reject[i]:
            n_rej += 1
    apply = n_rej < n
    mx = -np.inf
    for i in range(n):
        if apply and reject[i]:
            log_w[i] = -np.inf
        v = log_w[i]
        if v != v:
            mx = np.nan
        elif v > mx and mx == mx:
            mx = v
    return n_rej, mx


def normalize_log_weights(log_w) -> np.ndarray:
    """Normalised weights exp(log_w - max) / sum; raises if no entry is finite or any is NaN."""
    log_w = np.asarray(log_w, dtype=float)
    if np.isnan(log_w).any():
        raise ValueError("normalize_log_weights: NaN log-weight")
    m = np.max(log_w)
    if not np.isfinite(m):
        raise ValueError(f"normalize_log_weights: no finite log-weight (max = {m})")
    w = np.exp(log_w - m)
    return w / w.sum()


def effective_sample_size(w, log: bool = False) -> float:
    """ESS = 1 / sum(w_i^2) of the normalised weights; pass log=True for log-weights."""
    if log:
        w = normalize_log_weights(w)
    else:
        w = np.asarray(w, dtype=float)
        w = w / w.sum()
    return float(1.0 / np.dot(w, w))


def systematic_resample(weights, rng: np.random.Generator) -> np.ndarray:
    """Low-variance (systematic) resampling: (N,) indices into the particles.

    One uniform offset u ~ U[0, 1/N); positions (u + k)/N are looked up in the normalised
    cumulative weights. Particle i is drawn floor(N w_i) or ceil(N w_i) times. Robust to
    round-off: the cumsum's last entry is forced to 1 and indices are clipped to N - 1.
    """
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or w.shape[0] == 0 or not _weights_ok(w):
        raise ValueError("systematic_resample: weights must be finite, >= 0, with positive sum")
    return _systematic_indices(w, rng.random())


@numba.njit(**NJIT)
def _weights_ok(w):
    total = 0.0
    for v in w:
        if not v >= 0.0:  # negative or NaN
            return False
        total += v
    return np.isfinite(total) and total > 0.0


@numba.njit(**NJIT)
def _systematic_indices(w, u):
    """`systematic_resample`'s lookup with the offset u in [0, 1): the cumulative weights as
    np.cumsum adds them, positions (u + k) / n, and the first index whose cumulative weight
    exceeds each position (np.searchsorted(side="right"), as one merge: positions ascend)."""
    n = w.shape[0]
    c = np.cumsum(w)
    last = c[n - 1]
    for i in range(n):
        c[i] /= last
    c[n - 1] = 1.0
    idx = np.empty(n, np.int64)
    i = 0
    for k in range(n):
        pos = (u + k) / n
        while i < n and c[i] <= pos:
            i += 1
        idx[k] = min(i, n - 1)
    return idx


def weighted_mean_cov(particles, w, angle_column="auto"):
    """Weighted mean (D,) and covariance (D, D) of particles (N, D) with weights (N,).

    Weights are normalised here. angle_column: index of an angle [rad] column that gets a
    circular mean (atan2 of weighted sin/cos) and wrapped residuals; "auto" means column 2
    if D == 3 (x, y, yaw), None means no angle column. The covariance is the weighted
    (biased, sum w = 1) second moment about the mean.
    """
    x = np.asarray(particles, dtype=float)
    w = np.asarray(w, dtype=float)
    w = w / w.sum()
    n_dim = x.shape[1]
    if angle_column == "auto":
        angle_column = 2 if n_dim == 3 else None
    mean = w @ x
    if angle_column is not None:
        th = x[:, angle_column]
        mean[angle_column] = np.arctan2(w @ np.sin(th), w @ np.cos(th))
    res = x - mean
    if angle_column is not None:
        res[:, angle_column] = (res[:, angle_column] + np.pi) % (2.0 * np.pi) - np.pi
    cov = (res * w[:, None]).T @ res
    return mean, 0.5 * (cov + cov.T)
