"""The experiment's statistics on hand-made data: the paper's definitions (goal distance and
execution time over successful trials), sample sd, bootstrap and exact binomial intervals,
Mann-Whitney U and Fisher's exact test; the table, CSV, figures and index."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
from scipy import stats

from drake_hand.experiments.report import (
    all_comparisons, bootstrap_mean_ci, describe, plot_results, results_csv, results_table,
    significance, success_rate, summarize_modes, write_index)


def _result(sensing, err, dist, time_s, success=True):
    return {"sensing": sensing, "seed": 0, "success": success, "avg_pose_error_mm": err,
            "final_goal_distance_mm": dist, "execution_time_s": time_s,
            "real_time_factor": 0.5, "first_contact_time_s": 6.0,
            "series": {"t": [6.0, 6.5, 7.0], "true_xy": [[0, 0]] * 3,
                       "est_xy": [[0.001 * (err or 0), 0]] * 3}}


PROX = ((3.0, 7.0, 20.0), (4.0, 8.0, 25.0), (5.0, 7.5, 30.0), (3.5, 8.5, 22.0))
TACT_OK = ((9.0, 12.0, 40.0), (10.0, 14.0, 45.0), (11.0, 13.0, 50.0))


def _results():
    prox = [_result("proximity", *v) for v in PROX]
    tact = [_result("tactile", *v) for v in TACT_OK]
    tact.append(_result("tactile", 20.0, 40.0, 60.0, success=False))
    fid = [_result("fiducial", None, 6.0, 15.0), _result("fiducial", None, 7.0, 17.0)]
    return fid + prox + tact


def test_describe_sample_sd_and_bootstrap_interval():
    v = [1.0, 2.0, 4.0, 8.0]
    d = describe(v)
    assert d["n"] == 4 and d["mean"] == pytest.approx(3.75)
    assert d["sd"] == pytest.approx(np.std(v, ddof=1))  # sample sd, not ddof = 0
    assert d["sd"] != pytest.approx(np.std(v))
    lo, hi = d["ci95"]
    assert lo < d["mean"] < hi and 1.0 <= lo and hi <= 8.0
    ref = stats.bootstrap((np.asarray(v),), np.mean, n_resamples=9999, method="BCa",
                          rng=np.random.default_rng(0)).confidence_interval
    assert [lo, hi] == pytest.approx([ref.low, ref.high])
    assert describe([5.0]) == {"n": 1, "mean": 5.0, "sd": None, "ci95": None}
    assert describe([])["mean"] is None
    assert bootstrap_mean_ci([2.0, 2.0, 2.0]) == [2.0, 2.0]


def test_success_rate_exact_binomial():
    s = success_rate(7, 10)
    assert s["rate"] == pytest.approx(0.7)
    # Clopper-Pearson for 7/10 (tables: 0.3475, 0.9333)
    assert s["ci95"] == pytest.approx([0.3475, 0.9333], abs=1e-4)
    assert success_rate(10, 10)["ci95"][1] == 1.0
    assert success_rate(10, 10)["ci95"][0] == pytest.approx(0.025 ** 0.1)  # (alpha/2)^(1/n)
    assert success_rate(0, 0)["rate"] is None


def test_paper_definitions_successful_trials_only():
    m = summarize_modes(_results())
    assert list(m) == ["fiducial", "proximity", "tactile"]
    t = m["tactile"]
    assert t["success"]["k"] == 3 and t["success"]["n"] == 4
    # goal distance and execution time over the 3 successful tactile trials (the paper's) ...
    assert t["goal_distance_mm"]["mean"] == pytest.approx(13.0)
    assert t["goal_distance_mm"]["sd"] == pytest.approx(np.std([12, 14, 13], ddof=1))
    assert t["execution_time_s"]["mean"] == pytest.approx(45.0)
    # ... and the goal distance over all trials as the extra column; pose error over all
    assert t["goal_distance_all_mm"]["mean"] == pytest.approx(np.mean([12, 14, 13, 40]))
    assert t["avg_pose_error_mm"]["n"] == 4
    assert m["fiducial"]["avg_pose_error_mm"]["n"] == 0


def test_table_and_csv():
    table = results_table(_results())
    lines = table.splitlines()
    assert lines[0].startswith("|  | Success [95 % CI] | Avg. pose err. (mm)")
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in lines[2:]}
    assert list(rows) == ["fiducial", "proximity", "tactile"]
    assert rows["tactile"][0].startswith("3/4 (75 %, [19, 99] %)")
    assert rows["fiducial"][1] == "-"
    sd = np.std([3, 4, 5, 3.5], ddof=1)
    assert rows["proximity"][1].startswith(f"{np.mean([3, 4, 5, 3.5]):.1f} ± {sd:.1f} [")
    assert rows["tactile"][2].startswith("13.0 ± 1.0 [") and rows["tactile"][2].endswith("(n=3)")
    assert rows["tactile"][3].startswith(f"{np.mean([12, 14, 13, 40]):.1f}")
    data = list(csv.DictReader(io.StringIO(results_csv(_results()))))
    tact = next(r for r in data if r["mode"] == "tactile")
    assert int(tact["successes"]) == 3 and int(tact["trials"]) == 4
    assert float(tact["goal_distance_mm_mean"]) == pytest.approx(13.0)
    assert float(tact["execution_time_s_sd"]) == pytest.approx(5.0)
    assert tact["goal_distance_all_mm_n"] == "4"


def test_mann_whitney_and_fisher():
    sig = significance(_results())
    assert set(sig) == {"avg_pose_error_mm", "goal_distance_mm", "goal_distance_all_mm",
                        "execution_time_s", "success"}
    ref = stats.mannwhitneyu([3.0, 4.0, 5.0, 3.5], [9.0, 10.0, 11.0, 20.0],
                             alternative="two-sided")
    assert sig["avg_pose_error_mm"]["U"] == pytest.approx(ref.statistic) == 0.0
    assert sig["avg_pose_error_mm"]["p"] == pytest.approx(ref.pvalue)
    assert sig["execution_time_s"]["n_tactile"] == 3  # successful only
    f = sig["success"]
    assert f["table"] == [[4, 0], [3, 1]]
    assert f["p"] == pytest.approx(stats.fisher_exact([[4, 0], [3, 1]]).pvalue)
    # the README's example: 10/10 vs 7/10 is not significant (p = 0.21)
    many = ([_result("proximity", 3.0, 7.0, 20.0)] * 10
            + [_result("tactile", 9.0, 12.0, 40.0)] * 7
            + [_result("tactile", 9.0, 12.0, 40.0, success=False)] * 3)
    assert significance(many)["success"]["p"] == pytest.approx(0.2105, abs=1e-4)
    # fewer than two values per side: no U test, but the counts are still compared
    assert set(significance([r for r in _results() if r["sensing"] != "tactile"])) == set()
    assert set(all_comparisons(_results())) == {
        "fiducial_vs_proximity", "fiducial_vs_tactile", "proximity_vs_tactile"}


def test_figures_and_index(tmp_path):
    results = _results()
    figs = plot_results(results, tmp_path, caption="test machine")
    assert [p.name for p in figs] == ["results_bars.png", "pose_error_over_time.png",
                                      "success_rates.png"]
    assert all(p.stat().st_size > 1000 for p in figs)
    replay = tmp_path / "replays" / "proximity_0.html"
    replay.parent.mkdir()
    replay.write_text("<html></html>")
    summary = {"modes": summarize_modes(results), "comparisons": all_comparisons(results),
               "seed_set_description": "evaluation seeds 10000..10003 (4)",
               "scenario": "default.yaml", "scenario_hash": "ab" * 32, "machine": {}}
    index = write_index(tmp_path, summary, figs, {"proximity": replay}, [])
    text = index.read_text()
    assert 'href="replays/proximity_0.html"' in text
    assert all(f'src="{p.name}"' in text for p in figs)
    assert "Fisher" in text and "evaluation seeds" in text


def test_replay_legend():
    from drake_hand.experiments.replay_page import legend_items, with_legend

    page = with_legend("<html><body><div id='meshcat'></div></body></html>",
                       {"sensing": "proximity", "seed": 10000, "seed_set": "evaluation",
                        "success": True, "avg_pose_error_mm": 2.5,
                        "final_goal_distance_mm": 4.0, "execution_time_s": 6.1,
                        "first_contact_time_s": 6.0})
    assert page.index("drake-hand-legend") < page.index("</body>")
    labels = [label for _, label in legend_items()]
    assert all(label in page for label in labels)
    assert "ground truth" in labels[0] and "rgb(26,191,51)" in page  # the green object
    assert "proximity, seed 10000 (evaluation): success" in page and "2.5 mm" in page


def test_bench_marks_the_rounds_a_slowed_machine_ran_and_keeps_every_decision():
    """The speed probe beside each round names the rounds run while the machine was slowed
    (above SLOW_PROBE_RATIO x the run's fastest probe); the usual-speed figures leave exactly
    those out, while the JSON's all-rounds figures keep them."""
    from drake_hand.experiments.bench import _machine_speed
    from drake_hand.experiments.machine import cpu_steal_jiffies, speed_probe_ms

    probes = [10.0, 12.4, 31.0, 10.5, 25.0, 11.0]
    ms = [150.0, 160.0, 420.0, 155.0, 380.0, 165.0]
    r = _machine_speed(probes, ms, (100, 10_000), (150, 20_000))
    assert r["slowed_rounds"] == 2 and r["speed_probe_ms_min"] == 10.0
    assert r["decision_ms_median_usual_speed"] == 157.5  # 150, 155, 160, 165
    assert r["decision_ms_p95_usual_speed"] < 170 < max(ms)
    assert r["cpu_steal_fraction"] == 50 / 10_000
    assert _machine_speed(probes, ms, None, None)["cpu_steal_fraction"] is None
    assert speed_probe_ms() > 0
    steal, total = cpu_steal_jiffies() or (0, 1)
    assert 0 <= steal <= total


def test_consistency_summary_per_mode_from_the_series():
    """The report's estimate consistency: medians over a mode's trials of the metrics
    recomputed from each series; a trial whose errors are 10x its spread reads 10x the
    consistent one's ratio; fiducial and spread-less (older) series are left out."""
    from drake_hand.experiments.report import consistency_lines, consistency_summary

    rng = np.random.default_rng(1)
    t = np.arange(0.0, 60.0, 0.01)
    std = np.full((len(t), 2), 0.002)

    def trial(sensing, scale):
        est = rng.normal(size=(len(t), 2)) * std * scale
        return {"sensing": sensing, "first_contact_time_s": 0.0,
                "series": {"t": t.tolist(), "true_xy": np.zeros((len(t), 2)).tolist(),
                           "est_xy": est.tolist(), "est_std": std.tolist()}}

    results = [trial("proximity", 1.0) for _ in range(3)] + [trial("tactile", 10.0)]
    results += [trial("fiducial", 1.0), _result("proximity", 3.0, 7.0, 20.0)]
    c = consistency_summary(results)
    assert set(c) == {"proximity", "tactile"} and c["proximity"]["trials"] == 3
    assert c["proximity"]["error_to_spread_median"] == pytest.approx(np.sqrt(np.log(2)), rel=0.05)
    assert c["proximity"]["error_outside_99_fraction"] == pytest.approx(0.01, abs=0.005)
    assert c["tactile"]["error_to_spread_median"] == pytest.approx(
        10 * np.sqrt(np.log(2)), rel=0.05)
    assert "tactile: error / spread 8." in consistency_lines(c)[1]
