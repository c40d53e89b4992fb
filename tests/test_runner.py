"""Seed sets, resume, local worker processes and a real Dask cluster running short trials."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from drake_hand.experiments.runner import is_done, make_jobs, pending, run_jobs
from drake_hand.experiments.seeds import SeedError, classify, parse_seeds, seed_streams
from drake_hand.scenario import load_scenario


def test_seed_sets():
    assert parse_seeds("tuning", 3).seeds == (0, 1, 2)
    ev = parse_seeds("evaluation", 3)
    assert ev.name == "evaluation" and ev.seeds == (10000, 10001, 10002)
    assert parse_seeds("10005:10008", 99).seeds == (10005, 10006, 10007)
    assert parse_seeds("10005:10008", 1).name == "evaluation"
    assert parse_seeds("5:8", 1).name == "tuning"
    assert parse_seeds("998:1002", 1).name == "custom"  # leaves the tuning set
    assert classify([3, 10001]) == "custom"
    listed = parse_seeds("16,3,26", 1)
    assert listed.seeds == (16, 3, 26) and listed.name == "tuning"
    assert parse_seeds("10003,10001", 1).name == "evaluation"
    for bad in ("eval", "5:5", "8:5", "-1:3", "a:b", "3,3", "3,", ",3", "3;4"):
        with pytest.raises(SeedError, match="--seeds"):
            parse_seeds(bad, 3)
    with pytest.raises(SeedError, match="tuning set"):
        parse_seeds("tuning", 1001)
    s = seed_streams(10003)
    assert s["estimator"] == 10003 and s["tof"] == 11003 and s["controller"] == 12003
    assert s["world"][0] == 10003
    # the tuning seeds' streams are those the trials had before the seed sets existed
    assert seed_streams(0) | {"world": None} == {"trial": 0, "tof": 1000, "estimator": 0,
                                                 "controller": 2000, "world": None}


def test_resume_needs_same_scenario_hash_and_seed(tmp_path):
    s = load_scenario()
    jobs = make_jobs(s, ["proximity"], parse_seeds("tuning", 2), tmp_path)
    assert len(pending(jobs)) == 2
    assert jobs[0].replay_path is not None and jobs[1].replay_path is None
    p = tmp_path / "trials"
    p.mkdir()
    done = {"scenario_hash": jobs[0].scenario_hash, "seed": jobs[0].seed}
    (tmp_path / "trials" / jobs[0].result_path.split("/")[-1]).write_text(json.dumps(done))
    assert is_done(jobs[0]) and pending(jobs) == [jobs[1]]
    # the same seed under a changed scenario is a different trial
    s.object.mass = 0.2
    changed = make_jobs(s, ["proximity"], parse_seeds("tuning", 2), tmp_path)
    assert changed[0].scenario_hash != jobs[0].scenario_hash
    assert len(pending(changed)) == 2
    # a file with the right name but another hash (or seed) is not trusted
    (tmp_path / "trials" / jobs[1].result_path.split("/")[-1]).write_text(
        json.dumps({"scenario_hash": "0" * 64, "seed": jobs[1].seed}))
    assert not is_done(jobs[1])


@pytest.mark.slow
def test_dask_local_cluster_runs_two_short_trials(tmp_path):
    """A real distributed.LocalCluster (2 worker processes, loopback only, no dashboard):
    each worker rebuilds the scenario from its YAML and runs its own Diagram."""
    distributed = pytest.importorskip("distributed")
    s = load_scenario()
    s.estimator.num_particles = 50
    jobs = make_jobs(s, ["fiducial"], parse_seeds("10000:10002", 0), tmp_path,
                     replays=False, max_time=1.5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        results = run_jobs(jobs, cluster=client)
        pids = client.run(lambda: __import__("os").getpid())
    assert len(pids) == 2
    assert [r["seed"] for r in results] == [10000, 10001]
    for job, r in zip(jobs, results):
        assert r["seed_set"] == "evaluation" and r["scenario_hash"] == job.scenario_hash
        assert r["seeds"]["tof"] == 1000 + job.seed
        assert r["simulated_time_s"] == pytest.approx(1.5)
        assert is_done(job)
    assert not pending(jobs)


@pytest.mark.slow
def test_experiment_workers_then_resume(tmp_path):
    """`experiment --workers 2` runs trials in two processes; a rerun runs none of them."""
    args = [sys.executable, "-m", "drake_hand.cli", "experiment", "--sensing", "fiducial",
            "--seeds", "10000:10002", "--duration", "1.5", "--no-replays", "--workers", "2",
            "--out", str(tmp_path)]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "2 to run on 2 worker processes" in r.stderr
    assert "\r" not in r.stderr  # a log gets lines, not a bar's redraws
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seed_set"] == "evaluation" and summary["seeds"] == [10000, 10001]
    assert summary["modes"]["fiducial"]["success"]["n"] == 2
    for name in ("table.md", "table.csv", "tests.md", "index.html", "results_bars.png",
                 "success_rates.png"):
        assert (tmp_path / name).is_file(), name
    files = sorted((tmp_path / "trials").glob("*.json"))
    stamps = [f.stat().st_mtime_ns for f in files]
    r = subprocess.run(args[:-2] + ["--workers", "1", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "2 already done, 0 to run" in r.stderr
    assert [f.stat().st_mtime_ns for f in files] == stamps
    # the report rebuilt from the trial files alone (a run cut short, or files gathered)
    (tmp_path / "summary.json").unlink()
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "report", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    rebuilt = json.loads((tmp_path / "summary.json").read_text())
    assert rebuilt["seeds"] == [10000, 10001] and rebuilt["seed_set"] == "evaluation"
    assert rebuilt["modes"] == summary["modes"]


def test_scenario_text_runs_the_scenario_its_file_twin_runs(tmp_path):
    """`--scenario-text` on top of a file gives the scenario (and hash) of the file that spells
    the same fields out: a rerun that way resumes the file's trial; other text runs anew."""
    def run(*extra):
        r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "experiment", "--sensing",
                            "fiducial", "--seeds", "10000:10001", "--duration", "0.3",
                            "--no-replays", "--out", str(tmp_path), *extra],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-3000:]
        return r.stderr

    run("--scenario", "diagrams/still_contact.yaml")
    assert "1 already done, 0 to run" in run(
        "--scenario", "diagrams/default.yaml",
        "--scenario-text", "{estimator: {still_contact_mm: 4.0}}")
    assert "0 already done, 1 to run" in run(
        "--scenario", "diagrams/default.yaml",
        "--scenario-text", "{estimator: {still_contact_mm: 3.0}}")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "still_contact_mm: 3.0" in json.dumps(summary)


def test_bad_seeds_option_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "experiment", "--seeds",
                        "later", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "--seeds" in r.stderr and len(r.stderr.splitlines()) == 1


def test_line_progress_writes_lines_not_redraws():
    import io
    import time

    from drake_hand.experiments.progress import LineProgress, progress_bar

    buf = io.StringIO()
    bar = progress_bar(10, desc="experiment", unit="trials", period=0.05, file=buf)
    assert isinstance(bar, LineProgress)  # a StringIO is not a terminal
    bar.update(1)  # the first update writes a line
    for _ in range(5):
        bar.refresh()  # within the period: nothing
    time.sleep(0.06)
    bar.set_postfix_str("0 unsuccessful")
    bar.refresh()
    bar.update(9)
    bar.close()
    bar.close()
    lines = buf.getvalue().splitlines()
    assert "\r" not in buf.getvalue()
    assert lines[0].startswith("experiment: 1/10 trials")
    assert lines[1].startswith("experiment: 1/10 trials") and "0 unsuccessful" in lines[1]
    assert lines[-1].startswith("experiment: 10/10 trials") and len(lines) == 3


def test_a_trial_that_raises_does_not_stop_the_others(tmp_path):
    """One job's scenario cannot be read in the worker: its traceback is kept beside its result
    path, the other trial still runs and is returned, and the failed one stays pending."""
    import dataclasses as dc

    from drake_hand.experiments.runner import error_path

    jobs = make_jobs(load_scenario(), ["proximity"], parse_seeds("0:2", 2), tmp_path,
                     replays=False, max_time=0.3)
    jobs[0] = dc.replace(jobs[0], scenario_yaml="object: {mass: not-a-number}\n")
    results = run_jobs(jobs)
    assert [r["seed"] for r in results] == [1]
    assert pending(jobs) == [jobs[0]]
    text = error_path(jobs[0]).read_text()
    assert "not-a-number" in text.splitlines()[0] and "Traceback" in text
    assert not error_path(jobs[1]).exists()
