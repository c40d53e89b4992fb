"""`drake-hand compare`: two experiments paired by seed, against hand-computed answers."""

import json

import numpy as np
from scipy import stats
from typer.testing import CliRunner

from drake_hand.cli import app
from drake_hand.experiments.paired import paired_trials


def _write(directory, seed, success, err, time_s, goal_mm, sensing="proximity"):
    d = directory / "trials"
    d.mkdir(parents=True, exist_ok=True)
    t = np.arange(0.0, 20.0, 0.5)
    series = {"t": t.tolist(), "true_xy": [[0.0, 0.045]] * len(t),
              "est_xy": [[0.0, 0.045]] * len(t), "phase": [1] * len(t),
              "beams_on_object": [2] * len(t)}
    r = {"sensing": sensing, "seed": seed, "success": success, "avg_pose_error_mm": err,
         "final_goal_distance_mm": goal_mm, "execution_time_s": time_s if success else None,
         "first_contact_time_s": 6.0, "estimate_lost": False, "goal_xy": [0.045, 0.045],
         "series": series}
    (d / f"{sensing}_{seed}_x.json").write_text(json.dumps(r))


def test_pairs_by_seed_with_mcnemar_and_wilcoxon(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    rng = np.random.default_rng(0)
    errs_a = rng.uniform(1.0, 3.0, 12)
    errs_b = errs_a - rng.uniform(0.1, 0.5, 12)  # B better on every seed
    # successes: A fails seeds 0-5, B fails only seed 0 -> discordant pairs: 5 only-B, 0 only-A
    for k in range(12):
        _write(a, k, k >= 6, errs_a[k], 10.0 + k, 5.0)
        _write(b, k, k >= 1, errs_b[k], 8.0 + k, 4.0)
    _write(a, 99, True, 1.0, 5.0, 1.0)  # seed only in A: not paired
    _write(b, 5, True, 9.0, 1.0, 1.0, sensing="tactile")  # another mode: ignored
    r = paired_trials(a, b)
    assert r["seeds"] == list(range(12))
    assert r["a_side"]["successes"] == 6 and r["b_side"]["successes"] == 11
    mc = r["mcnemar_exact"]
    assert (mc["only_a_succeeded"], mc["only_b_succeeded"]) == (0, 5)
    np.testing.assert_allclose(mc["p"], 2 * 0.5 ** 5)  # exact two-sided binomial
    w = r["wilcoxon"]
    np.testing.assert_allclose(w["p"], stats.wilcoxon(errs_a, errs_b).pvalue)
    assert w["b_lower_in"] == 12 and w["median_difference_mm_b_minus_a"] < 0
    t = r["execution_time_both_successful"]
    assert t["n"] == 6 and t["median_difference_s_b_minus_a"] == -2.0
    assert r["a_side"]["beams_on_object_mean"] == 2.0


def test_compare_cli_refuses_a_folder_without_trials(tmp_path):
    res = CliRunner().invoke(app, ["compare", str(tmp_path), str(tmp_path)])
    assert res.exit_code == 2 and "no trials/ folder" in res.output


def test_fiducial_pairs_have_no_pose_error_but_the_other_tests(tmp_path):
    """Fiducial trials record no pose error (None): the comparison pairs their successes,
    goal distances and times, and reports the pose error as absent instead of failing."""
    a, b = tmp_path / "a", tmp_path / "b"
    for k in range(6):
        _write(a, k, True, None, 10.0 + k, 3.0 + k, sensing="fiducial")
        _write(b, k, k > 0, None, 9.0 + k, 2.0 + k, sensing="fiducial")
    r = paired_trials(a, b, sensing="fiducial")
    assert r["a_side"]["avg_pose_error_mm_mean"] is None
    assert r["wilcoxon"]["n"] == 0 and "p" not in r["wilcoxon"]
    assert r["goal_distance"]["b_lower_in"] == 6
    assert r["execution_time_both_successful"]["n"] == 5
    out = CliRunner().invoke(app, ["compare", str(a), str(b), "--sensing", "fiducial"])
    assert out.exit_code == 0, out.output
    assert "pose error mean n/a" in out.output


def test_two_modes_pair_by_seed_from_one_directory(tmp_path):
    """`sensing_b`: A's proximity trials against B's fiducial ones on the same seeds (here one
    experiment directory holding both modes); the other modes' trials stay out."""
    d = tmp_path / "e"
    for k in range(8):
        _write(d, k, k >= 4, 2.0, 10.0, 5.0, sensing="proximity")
        _write(d, k, k >= 1, None, 9.0, 4.0, sensing="fiducial")
    _write(d, 3, True, 9.0, 1.0, 1.0, sensing="tactile")
    r = paired_trials(d, d, "proximity", "fiducial")
    assert r["sensing_b"] == "fiducial" and r["seeds"] == list(range(8))
    assert r["a_side"]["successes"] == 4 and r["b_side"]["successes"] == 7
    assert r["mcnemar_exact"] == {"only_a_succeeded": 0, "only_b_succeeded": 3, "p": 0.25}
    assert r["wilcoxon"]["n"] == 0  # fiducial has no pose error
    out = CliRunner().invoke(app, ["compare", str(d), str(d), "--sensing-b", "fiducial"])
    assert out.exit_code == 0, out.output
    assert "A " in out.output and "(proximity): 4/8" in out.output
    assert "(fiducial): 7/8" in out.output
    bad = CliRunner().invoke(app, ["compare", str(d), str(d), "--sensing-b", "sonar"])
    assert bad.exit_code == 2 and "--sensing-b" in bad.output and "sonar" in bad.output
