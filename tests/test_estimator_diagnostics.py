"""The estimator's diagnostics (issue 14): beams on the object at the estimate, the lost-estimate
summary."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.metrics import (
    NEES_99,
    TrialSeries,
    estimate_consistency,
    lost_episodes,
    summarize,
)
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import load_scenario


def test_beams_on_object_counts_beams_at_the_estimate():
    s = load_scenario()
    s.estimator.num_particles = 50
    est = ParticleFilterEstimator(s)
    q = preset_grasp(s)
    state = est.initial_state()
    assert est.beams_on_object(state) == -1  # no joints yet
    at_truth = dc.replace(state, q_prev=q)
    n_true = est.beams_on_object(at_truth)
    assert 1 <= n_true <= 8
    # Far from the hand no beam can end on the object; the port reports the same number.
    far = dc.replace(at_truth, mean=np.array([0.5, 0.5, 0.0]))
    assert est.beams_on_object(far) == 0
    ctx = est.CreateDefaultContext()
    ctx.get_mutable_abstract_state(0).set_value(at_truth)
    assert est.GetOutputPort("beams_on_object").Eval(ctx)[0] == n_true


def test_estimate_consistency_against_the_chi_square_answers():
    """An estimate whose errors are drawn from its own reported spread is consistent (the
    error-to-spread median sqrt(median chi2_2 / 2) = sqrt(ln 2) = 0.83, 1 % outside the 99 %
    ellipse); the same errors with a spread ten times too small are overconfident (the ratio
    ten times larger, nearly every sample outside)."""
    rng = np.random.default_rng(3)
    n = 20000
    t = np.arange(n) * 0.01
    std = np.column_stack([np.full(n, 0.002), np.full(n, 0.004)])
    true = np.zeros((n, 2))
    est = true + rng.normal(size=(n, 2)) * std
    c = estimate_consistency(t, true, est, std, first_contact_time=0.0)
    assert c["error_to_spread_median"] == pytest.approx(np.sqrt(np.log(2)), rel=0.03)
    assert c["error_outside_99_fraction"] == pytest.approx(0.01, abs=0.003)
    over = estimate_consistency(t, true, est, std / 10, first_contact_time=0.0)
    assert over["error_to_spread_median"] == pytest.approx(10 * np.sqrt(np.log(2)), rel=0.03)
    assert over["error_outside_99_fraction"] > 0.9
    # only the manipulation counts; the value at first contact is that sample's
    late = estimate_consistency(t, true, est, std, first_contact_time=t[5000])
    z = (est[5000] - true[5000]) / std[5000]
    assert late["error_to_spread_at_contact"] == pytest.approx(np.sqrt(z @ z / 2))
    assert NEES_99 == pytest.approx(-2 * np.log(0.01))  # chi2 with 2 dof: exponential
    assert estimate_consistency(t, true, est, std, None)["error_to_spread_median"] is None


def test_lost_episodes():
    t = np.round(np.arange(0, 10, 0.1), 9)
    err = np.full(t.shape, 0.002)
    err[(t >= 1.0) & (t < 2.5)] = 0.02  # 1.5 s: too short to count
    err[(t >= 4.0) & (t < 7.05)] = 0.02  # 3.1 s (to the first sample below)
    err[t >= 9.0] = 0.02  # open at the end, 0.9 s
    ep = lost_episodes(t, err)
    assert len(ep) == 1
    assert ep[0][0] == pytest.approx(4.0)
    assert ep[0][1] == pytest.approx(3.1)
    assert lost_episodes(t, np.full(t.shape, 0.0099)) == []


def test_summary_reports_lost_estimate():
    series = TrialSeries()
    for k in range(60):
        t = 0.1 * k
        est = [0.0, 0.0] if k < 20 else [0.015, 0.0]  # lost from 2 s on, for 3.9 s
        series.append(t, [0.0, 0.0], est, [0.001, 0.001], 1)
    m = summarize(series, [0.1, 0.0], 0.5, None, "proximity")
    assert m["estimate_lost"] and m["estimate_lost_at_s"] == pytest.approx(2.0)
    assert m["estimate_lost_duration_s"] == pytest.approx(3.9)
    assert m["error_outside_99_fraction"] == pytest.approx(40 / 55)  # 15 mm at a 1 mm spread
    m = summarize(series, [0.1, 0.0], 0.5, None, "fiducial")
    assert not m["estimate_lost"] and m["estimate_lost_duration_s"] == 0.0
    assert m["error_to_spread_median"] is None


def test_spread_ellipse_axes_and_turn():
    from drake_hand.estimation.visualization import spread_ellipse

    c, s = np.cos(0.5), np.sin(0.5)
    R = np.array([[c, -s], [s, c]])
    cov = np.zeros((3, 3))
    cov[:2, :2] = R @ np.diag([0.003 ** 2, 0.001 ** 2]) @ R.T
    axes, yaw = spread_ellipse(cov)
    np.testing.assert_allclose(axes, [0.006, 0.002], rtol=1e-9)
    assert np.isclose(np.sin(2 * (yaw - 0.5)), 0.0, atol=1e-9)  # the major axis, either way


def test_replay_draws_the_spread():
    from pydrake.geometry import Meshcat
    from pydrake.systems.framework import DiagramBuilder

    from drake_hand.estimation.visualization import add_estimator_visualization

    s = load_scenario()
    s.estimator.num_particles = 50
    meshcat = Meshcat()
    builder = DiagramBuilder()
    est = builder.AddSystem(ParticleFilterEstimator(s))
    add_estimator_visualization(builder, est, meshcat, s)
    for name in ("joint_position_measured", "tof_range_measured"):
        builder.ExportInput(est.GetInputPort(name), name)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("joint_position_measured").FixValue(ctx, preset_grasp(s))
    diagram.GetInputPort("tof_range_measured").FixValue(ctx, np.full(8, 255.0))
    diagram.ForcedPublish(ctx)
    assert meshcat.HasPath("/drake/estimator/spread/ellipse")
