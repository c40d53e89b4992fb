"""Tests of drake_hand.estimation.pf_core (ranges in mm)."""

import math

import numpy as np
import pytest
from scipy import stats

from drake_hand.estimation.pf_core import (
    beam_log_likelihood,
    effective_sample_size,
    normalize_log_weights,
    systematic_resample,
    tactile_truncate,
    validate_readings,
    weighted_mean_cov,
)


def scalar_beam_log_lik(z, z_star, sigma, w1, w2, z_max):
    """The paper's formula, one beam, written out with the math module."""
    gauss = math.exp(-0.5 * ((z - z_star) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))
    phi = lambda u: 0.5 * (1.0 + math.erf(u / math.sqrt(2.0)))  # noqa: E731
    mass = phi((z_max - z_star) / sigma) - phi((0.0 - z_star) / sigma)
    eta = 1.0 / (w1 * mass + w2)
    return math.log(eta * (w1 * gauss + w2 / z_max))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_likelihood_matches_scalar_loop(seed):
    rng = np.random.default_rng(seed)
    N, M = 40, 8
    z_meas = rng.uniform(0, 255, M)
    z_exp = np.clip(z_meas + rng.normal(0, 15, (N, M)), -5, 300)
    sigma, w1, w2, z_max = rng.uniform(2, 10), 0.9, 0.1, 255.0
    valid = rng.random(M) > 0.2
    got = beam_log_likelihood(z_meas, z_exp, sigma, w1, w2, z_max, valid_mask=valid)
    assert got.shape == (N,)
    for i in range(N):
        ref = sum(
            scalar_beam_log_lik(z_meas[j], z_exp[i, j], sigma, w1, w2, z_max)
            for j in range(M)
            if valid[j]
        )
        assert abs(got[i] - ref) < 1e-9
    # Default parameters are the paper's.
    got = beam_log_likelihood(z_meas, z_exp)
    ref = [sum(scalar_beam_log_lik(z_meas[j], z_exp[0, j], 5.0, 0.95, 0.05, 255.0)
               for j in range(M))]
    assert abs(got[0] - ref[0]) < 1e-9


def test_mixture_normalised_over_range():
    """eta makes each beam's density integrate to 1 over [0, z_max]."""
    z = np.linspace(0.0, 255.0, 2551)
    for z_star in (0.0, 3.0, 100.0, 253.0, 400.0):
        p = np.exp([beam_log_likelihood([zi], [[z_star]])[0] for zi in z])
        assert np.all(p > 0)
        assert np.trapezoid(p, z) == pytest.approx(1.0, abs=1e-4), z_star


def test_no_underflow_far_beams():
    z_meas = np.full(8, 20.0)
    z_exp = np.vstack([np.full(8, 20.0), np.full(8, 250.0), np.full(8, 1e6), np.full(8, np.inf)])
    ll = beam_log_likelihood(z_meas, z_exp)
    assert np.all(np.isfinite(ll))
    assert ll[0] > ll[1]
    w = normalize_log_weights(ll)
    assert np.isclose(w.sum(), 1.0) and np.all(w >= 0) and np.argmax(w) == 0
    # A product of 8 plain densities would underflow at this mismatch; the log form does not.
    ll = beam_log_likelihood(np.zeros(8), np.full((3, 8), 255.0), sigma=0.01)
    assert np.all(np.isfinite(ll))
    assert np.allclose(normalize_log_weights(ll), 1 / 3)


def test_all_invalid_beams_give_zero():
    ll = beam_log_likelihood(np.zeros(8), np.ones((5, 8)), valid_mask=np.zeros(8, bool))
    assert ll.shape == (5,) and np.all(ll == 0.0)


def test_tactile_truncate():
    z = np.array([5.0, 17.9, 18.0, 18.1, 255.0, np.inf])
    assert np.array_equal(tactile_truncate(z), [5.0, 17.9, 18.0, 18.0, 18.0, 18.0])
    assert np.array_equal(tactile_truncate(z, 10.0)[:2], [5.0, 10.0])
    assert np.isnan(tactile_truncate([np.nan]))[0]
    zz = np.full((3, 8), 100.0)
    assert np.all(tactile_truncate(zz) == 18.0)


def test_validate_readings():
    z = np.array([0.0, 12.5, np.nan, np.inf, -1.0, 255.0, 256.0, -np.inf])
    clean, valid, n_rej = validate_readings(z)
    assert n_rej == 5
    assert np.array_equal(valid, [True, True, False, False, False, True, False, False])
    assert np.all(np.isfinite(clean)) and np.array_equal(clean[valid], z[valid])
    assert np.isnan(z[2])  # input untouched
    _, valid, n_rej = validate_readings(z, z_max=100.0)
    assert n_rej == 6


# ---------------------------------------------------------------------------- resampling
def test_systematic_floor_ceil_and_unbiased():
    rng = np.random.default_rng(42)
    N = 20
    w = rng.gamma(0.5, size=N)
    w /= w.sum()
    Nw = N * w
    reps = 4000
    counts = np.empty((reps, N), int)
    for r in range(reps):
        idx = systematic_resample(w, rng)
        assert idx.shape == (N,) and idx.min() >= 0 and idx.max() < N
        assert np.all(np.diff(idx) >= 0)
        counts[r] = np.bincount(idx, minlength=N)
    # Systematic resampling's property: each count is floor(Nw) or ceil(Nw).
    assert np.all(counts >= np.floor(Nw) - 1e-9) and np.all(counts <= np.ceil(Nw) + 1e-9)
    # P(count = ceil) = frac(Nw): binomial test per particle (Bonferroni).
    frac = Nw - np.floor(Nw)
    for i in range(N):
        k = int(np.sum(counts[:, i] > np.floor(Nw[i])))
        if 1e-9 < frac[i] < 1 - 1e-9:
            assert stats.binomtest(k, reps, frac[i]).pvalue > 1e-3 / N
    # Totals match the expectation (chi-square; conservative, systematic has low variance).
    tot = counts.sum(axis=0)
    keep = Nw > 0.05
    exp = reps * Nw[keep]
    chi2 = np.sum((tot[keep] - exp) ** 2 / exp)
    assert stats.chi2.sf(chi2, keep.sum() - 1) > 1e-3


def test_systematic_round_off_and_edge_weights():
    rng = np.random.default_rng(0)
    N = 1000
    w = np.full(N, (1 - 1e-12) / N)  # cumsum ends at 1 - 1e-12
    for _ in range(200):
        idx = systematic_resample(w, rng)
        assert idx.max() <= N - 1
    w = np.zeros(N)
    w[-1] = 1.0
    assert np.all(systematic_resample(w, rng) == N - 1)
    w = np.zeros(N)
    w[0] = 1.0
    assert np.all(systematic_resample(w, rng) == 0)
    # Unnormalised weights are accepted; zero-weight particles are never drawn.
    w = np.array([0.0, 2.0, 0.0, 2.0])
    idx = systematic_resample(w, rng)
    assert sorted(idx) == [1, 1, 3, 3]
    with pytest.raises(ValueError):
        systematic_resample(np.zeros(4), rng)
    with pytest.raises(ValueError):
        systematic_resample(np.array([1.0, np.nan]), rng)


def test_ess_and_normalize():
    N = 500
    assert effective_sample_size(np.full(N, 3.0)) == pytest.approx(N)
    assert effective_sample_size(np.zeros(N), log=True) == pytest.approx(N)
    w = np.zeros(N)
    w[3] = 1.0
    assert effective_sample_size(w) == pytest.approx(1.0)
    lw = np.array([-1000.0, -1001.0, -np.inf])
    w = normalize_log_weights(lw)
    assert w == pytest.approx([1 / (1 + np.exp(-1)), np.exp(-1) / (1 + np.exp(-1)), 0.0])
    with pytest.raises(ValueError):
        normalize_log_weights([-np.inf, -np.inf])
    with pytest.raises(ValueError):
        normalize_log_weights([0.0, np.nan])


def test_weighted_mean_cov():
    rng = np.random.default_rng(1)
    x = rng.normal([0.01, 0.04], [0.002, 0.003], size=(20000, 2))
    w = rng.random(20000)
    m, c = weighted_mean_cov(x, w)
    wn = w / w.sum()
    assert m == pytest.approx(wn @ x)
    assert c == pytest.approx(np.cov(x.T, aweights=w, bias=True))
    # Angles straddling +-pi: circular mean near pi, small spread.
    th = np.array([np.pi - 0.1, -np.pi + 0.1, np.pi - 0.05, -np.pi + 0.05])
    x3 = np.column_stack([np.zeros(4), np.ones(4), th])
    m, c = weighted_mean_cov(x3, np.ones(4))
    assert abs(abs(m[2]) - np.pi) < 1e-12
    assert c[2, 2] == pytest.approx(np.mean([0.1**2, 0.1**2, 0.05**2, 0.05**2]))
    assert m[:2] == pytest.approx([0.0, 1.0])
    m, _ = weighted_mean_cov(x3, np.ones(4), angle_column=None)
    assert m[2] == pytest.approx(np.mean(th))
