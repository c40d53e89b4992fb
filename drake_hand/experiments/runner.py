"""Many trials: resume, local worker processes, or a Dask cluster.

A `TrialJob` is plain data (the scenario's canonical YAML text, the sensing mode, the seed),
so it pickles to any process or machine; the worker rebuilds the Scenario from the YAML and
builds its own Diagram (pydrake systems do not pickle). The worker returns the result; the
process that submitted the job writes it to `result_path`, so a cluster's workers need no
shared file system.

Resume: a job whose result file exists and records the same scenario hash and seed is not
run again (`pending`).

Engines: `workers=1` runs in this process; `workers=N` uses N local processes
(concurrent.futures with the "spawn" start method); `cluster=ADDRESS` submits to a Dask
distributed scheduler (`dask-scheduler` + `dask-worker`s on the cluster's machines, each
with this package installed). Dask, not Ray, because its `LocalCluster` starts in-process with
loopback-only TCP and no dashboard or other services, so the test runs the same client code
against a real cluster of processes, and its scheduler and workers are two plain commands.
"""

from __future__ import annotations

import dataclasses as dc
import json
from pathlib import Path

from drake_hand.experiments.machine import scenario_hash, scenario_yaml


@dc.dataclass(frozen=True)
class TrialJob:
    scenario_yaml: str  # canonical YAML of the scenario, sensing mode set (machine.scenario_yaml)
    scenario_hash: str
    sensing: str
    seed: int
    seed_set: str
    result_path: str
    replay_path: str | None = None  # write this trial's Meshcat replay here
    max_time: float | None = None
    task: dict | None = None  # what the generalization benchmark drew for this seed


def make_jobs(scenario, modes, seed_set, out_dir: Path, replays: bool = True,
              max_time: float | None = None) -> list[TrialJob]:
    """One job per (mode, seed); the first seed of each mode writes a replay when `replays`."""
    import copy

    out_dir = Path(out_dir)
    jobs = []
    for mode in modes:
        s = copy.deepcopy(scenario)
        s.estimator.sensing = mode
        text, digest = scenario_yaml(s), scenario_hash(s)
        for i, seed in enumerate(seed_set.seeds):
            jobs.append(TrialJob(
                scenario_yaml=text, scenario_hash=digest, sensing=mode, seed=int(seed),
                seed_set=seed_set.name,
                result_path=str(out_dir / "trials" / f"{mode}_{seed}_{digest[:12]}.json"),
                replay_path=(str(out_dir / "replays" / f"{mode}_{seed}.html")
                             if replays and i == 0 else None),
                max_time=max_time))
    return jobs


def is_done(job: TrialJob) -> bool:
    """The job's result file exists and records the job's scenario hash and seed."""
    p = Path(job.result_path)
    if not p.is_file():
        return False
    try:
        r = json.loads(p.read_text())
    except (OSError, ValueError):
        return False
    return r.get("scenario_hash") == job.scenario_hash and r.get("seed") == job.seed


def pending(jobs) -> list[TrialJob]:
    return [j for j in jobs if not is_done(j)]


def run_job(job: TrialJob) -> dict:
    """Runs one trial (in whatever process this is called); returns the result, with the
    replay's HTML under "_replay_html" when the job asks for one."""
    import logging

    from pydrake.common.yaml import yaml_load_typed

    from drake_hand.experiments.trial import run_trial
    from drake_hand.scenario import Scenario, validate

    logging.getLogger("drake").setLevel(logging.WARNING)
    scenario = yaml_load_typed(schema=Scenario, data=job.scenario_yaml)
    validate(scenario)
    meshcat = None
    if job.replay_path is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    result = run_trial(scenario, meshcat=meshcat, seed=job.seed, progress=False,
                       max_time=job.max_time)
    result["seed_set"] = job.seed_set
    if job.task is not None:
        result["task"] = job.task
    if result["scenario_hash"] != job.scenario_hash:  # the YAML round trip changed a value
        raise RuntimeError(f"scenario hash changed in the worker: {result['scenario_hash']} "
                           f"!= {job.scenario_hash}")
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        from drake_hand.experiments.replay_page import with_legend

        result["_replay_html"] = with_legend(meshcat.StaticHtml(), result)
    return result


def save_result(job: TrialJob, result: dict) -> dict:
    """Writes the result (and its replay) where the job says; returns it without the HTML."""
    result = dict(result)
    replay = result.pop("_replay_html", None)
    p = Path(job.result_path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, default=float))
    tmp.replace(p)  # a crash mid-write leaves no half file that resume would trust
    if replay is not None and job.replay_path is not None:
        rp = Path(job.replay_path)
        rp.parent.mkdir(parents=True, exist_ok=True)
        rp.write_text(replay)
    return result


def error_path(job: TrialJob) -> Path:
    """Where a trial that raised leaves its traceback (beside its result path)."""
    return Path(job.result_path).with_suffix(".error.txt")


def run_jobs(jobs, workers: int = 1, cluster: str | None = None, progress=None,
             on_result=None) -> list[dict]:
    """Runs every job not already done (resume) and returns the results of the jobs that have
    one, in the jobs' order (finished ones read back from their files). A trial that raises
    does not stop the others: its traceback goes to `error_path(job)` (no result file, so a
    rerun retries it) and it is left out of the list. `progress` is a bar with
    `update()`/`set_postfix_str()` (experiments.progress); `on_result(job, result)` is
    called as each trial finishes."""
    todo = pending(jobs)
    done_before = len(jobs) - len(todo)
    if progress is not None and done_before:
        progress.update(done_before)
    failures, errors = [0], [0]

    def finished(job, result):
        if isinstance(result, BaseException):
            import traceback

            p = error_path(job)
            p.parent.mkdir(parents=True, exist_ok=True)
            head = (str(result).strip().splitlines() or [""])[0]
            p.write_text(f"{type(result).__name__}: {head}\n\n"
                         + "".join(traceback.format_exception(result)))
            errors[0] += 1
        else:
            result = save_result(job, result)
            error_path(job).unlink(missing_ok=True)
            failures[0] += not result["success"]
            if on_result is not None:
                on_result(job, result)
        if progress is not None:
            progress.set_postfix_str(f"{failures[0]} unsuccessful"
                                     + (f", {errors[0]} raised" if errors[0] else "")
                                     + (f", {done_before} resumed" if done_before else ""))
            progress.update(1)

    if todo and cluster is not None:
        _run_dask(todo, cluster, finished, progress)
    elif todo and workers > 1:
        _run_processes(todo, workers, finished, progress)
    else:
        for job in todo:
            try:
                result = run_job(job)
            except Exception as e:
                result = e
            finished(job, result)
    return [json.loads(Path(j.result_path).read_text()) for j in jobs
            if Path(j.result_path).is_file()]


def _collect(futures: dict, finished, progress, poll: float = 0.5) -> None:
    """Hands each future's result to `finished` as it completes; between completions the
    progress bar is refreshed (a log gets its periodic line while trials run)."""
    import time

    remaining = dict(futures)
    while remaining:
        for f in [f for f in remaining if f.done()]:
            job = remaining.pop(f)
            try:
                result = f.result()
            except Exception as e:  # the trial raised (or its worker died): keep the others
                result = e
            finished(job, result)
        if remaining:
            time.sleep(poll)
            if progress is not None:
                progress.refresh()


def _run_processes(jobs, workers: int, finished, progress=None) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        _collect({pool.submit(run_job, job): job for job in jobs}, finished, progress)


def _run_dask(jobs, address, finished, progress=None) -> None:
    """`address` is a scheduler address ("tcp://host:8786") or a distributed.Client."""
    from distributed import Client

    client = address if isinstance(address, Client) else Client(address)
    try:
        # pure=False: two jobs never share a key; retries survive a worker lost mid-trial
        _collect({client.submit(run_job, job, pure=False, retries=1): job for job in jobs},
                 finished, progress)
    finally:
        if client is not address:
            client.close()
