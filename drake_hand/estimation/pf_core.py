"""Particle-filter math (paper Sec. III-C, IV-A/B): beam sensor model, resampling, moments.

Pure numpy / scipy, no Drake. Ranges are in mm (the VL6180X's unit, 0..255); particle
states are object positions in W [m] (optionally with a yaw angle [rad] as third column).
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from drake_hand.sensing.vl6180x import tactile_truncate  # noqa: F401  (one implementation)

__all__ = [
    "beam_log_likelihood",
    "effective_sample_size",
    "normalize_log_weights",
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

    z_meas (M,) measured ranges [mm]; z_exp (N, M) expected ranges [mm] per particle (a miss
    should be passed as the device's no-target value, e.g. z_max; +inf is tolerated and
    reduces that beam to the uniform term). sigma [mm]. valid_mask (M,) bool: False beams are
    skipped (contribute 0). Returns (N,) log-likelihoods (finite for finite inputs).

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
    if shared is not None:
        z_common, distinct = np.asarray(shared[0], float), np.asarray(shared[1], bool)
    # A beam mask leaves the (N, M) array with beam-major strides (numpy's boolean indexing).
    rows = z_exp.ndim == 1 or (valid_mask is None and z_exp.flags.c_contiguous)
    if valid_mask is not None:
        valid_mask = np.asarray(valid_mask, dtype=bool)
        z_meas = z_meas[valid_mask]
        z_exp = z_exp[..., valid_mask]
        if shared is not None:
            z_common, distinct = z_common[valid_mask], distinct[..., valid_mask]
    if z_meas.size == 0:
        return np.zeros(z_exp.shape[:-1])
    # Beam-major: (M, ...) views, so the sum over beams adds whole rows (the filter's arrays
    # are stored that way already, see BeamSensorModel.expected_readings).
    z_col = z_meas.reshape((-1,) + (1,) * (z_exp.ndim - 1))
    z_t = np.moveaxis(z_exp, -1, 0)
    if shared is None:
        return _sum_over_beams(_beam_log_terms(z_col, z_t, sigma, w1, w2, z_max), rows)
    # Beams on which some particle sees something else than the common reading are evaluated
    # per particle, the others once.
    distinct_t = np.moveaxis(distinct, -1, 0)
    per_particle = distinct_t.reshape(distinct_t.shape[0], -1).any(axis=1)
    if per_particle.all():
        return _sum_over_beams(_beam_log_terms(z_col, z_t, sigma, w1, w2, z_max), rows)
    terms = np.empty(z_t.shape)
    common = ~per_particle
    terms[common] = _beam_log_terms(z_col[common], z_common[common].reshape(z_col[common].shape),
                                    sigma, w1, w2, z_max)
    if per_particle.any():
        terms[per_particle] = _beam_log_terms(z_col[per_particle], z_t[per_particle], sigma, w1,
                                              w2, z_max)
    return _sum_over_beams(terms, rows)


# Phi(x) rounds to exactly 1.0 for x >= _NDTR_ONE, and Phi(x) for x <= -_NDTR_ONE is below half
# a unit in the last place of any mass in [0.5, 1] (so subtracting it changes nothing): the
# likelihood skips those evaluations (a third of the update's time) with the same result.
_NDTR_ONE = 8.5
assert ndtr(_NDTR_ONE) == 1.0 and ndtr(-_NDTR_ONE) < 0.25 * np.spacing(0.5)


def _beam_log_terms(z_meas, z_exp, sigma, w1, w2, z_max) -> np.ndarray:
    """log(eta (w1 N(z; z*, sigma^2) + w2 / z_max)) elementwise (z_meas broadcast on z_exp).

    The formula of the module's first version, operation for operation (the same numbers to
    the last bit), with fewer temporaries, and Phi evaluated only where it is not exactly 1
    (or negligible) in double precision."""
    inv_s = 1.0 / sigma
    r = np.subtract(z_meas, z_exp)
    r *= inv_s
    g = np.multiply(0.5, r)
    g *= r
    log_gauss = np.subtract(np.log(w1) - np.log(sigma) - _LOG_SQRT_2PI, g, out=g)
    log_unif = np.log(w2 / z_max) if w2 > 0.0 else -np.inf
    if log_unif == -np.inf:
        log_mix = log_gauss
    else:  # log(exp(a) + exp(b)) = max(a, b) + log1p(exp(-|a - b|))
        m = np.maximum(log_gauss, log_unif)
        e = np.subtract(log_gauss, log_unif, out=r)
        np.abs(e, out=e)
        np.negative(e, out=e)
        np.exp(e, out=e)
        np.log1p(e, out=e)
        e += m
        log_mix = e
    # eta's Gaussian mass over [0, z_max]: Phi((z_max - z*)/sigma) - Phi(-z*/sigma).
    z_exp = np.asarray(z_exp, float)
    if np.any(z_exp > z_max):  # not from the filter (it reports at most z_max)
        mass = ndtr((z_max - z_exp) * inv_s) - ndtr(-z_exp * inv_s)
    else:
        mass = np.ones(z_exp.shape)
        near_max = z_exp > z_max - _NDTR_ONE * sigma
        if near_max.any():
            mass[near_max] = ndtr((z_max - z_exp[near_max]) * inv_s)
        near_zero = z_exp < _NDTR_ONE * sigma
        if near_zero.all():
            mass -= ndtr(-z_exp * inv_s)
        elif near_zero.any():
            mass[near_zero] -= ndtr(-z_exp[near_zero] * inv_s)
    mass *= w1
    mass += w2
    np.log(mass, out=mass)
    log_mix -= mass
    return log_mix


def _sum_over_beams(terms, rows_contiguous: bool) -> np.ndarray:
    """terms (M, ...) summed over M in the order of the first version's np.sum(axis=-1), so the
    result is the same to the last bit: numpy adds a contiguous row of M pairwise (a tree for
    8, in sequence below 8); a row with strides (after a beam mask, or a beam-major input)
    in sequence."""
    m = terms.shape[0]
    if not rows_contiguous:
        out = terms[0].copy()
        for k in range(1, m):
            out += terms[k]
        return out
    if m == 8:
        t = terms
        return ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]))
    if m < 8:
        out = terms[0].copy()
        for k in range(1, m):
            out += terms[k]
        return out
    return np.ascontiguousarray(np.moveaxis(terms, 0, -1)).sum(axis=-1)


def validate_readings(z, z_max: float = 255.0):
    """Reject NaN, inf, negative or > z_max [mm] readings.

    Returns (z_clean, valid, n_rejected): z_clean is a float copy with rejected entries set
    to z_max (so downstream arithmetic stays finite; pass `valid` to skip them), valid is a
    bool mask of the same shape.
    """
    z = np.array(z, dtype=float)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(z) & (z >= 0.0) & (z <= z_max)
    z[~valid] = z_max
    return z, valid, int(np.count_nonzero(~valid))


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
    n = w.shape[0]
    total = w.sum()
    if not (np.isfinite(total) and total > 0.0) or (w < 0.0).any():
        raise ValueError("systematic_resample: weights must be finite, >= 0, with positive sum")
    c = np.cumsum(w)
    c /= c[-1]
    c[-1] = 1.0
    positions = (rng.random() + np.arange(n)) / n
    idx = np.searchsorted(c, positions, side="right")
    return np.minimum(idx, n - 1, out=idx)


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
