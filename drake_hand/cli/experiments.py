"""`drake-hand trial` (the main job) and `drake-hand experiment` (the paper's comparison)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import load_scenario_or_exit, write_json, write_replay


class Sensing(str, Enum):
    proximity = "proximity"
    tactile = "tactile"
    fiducial = "fiducial"


def _summary_lines(r: dict) -> list[str]:
    def f(v, unit, fmt="{:.2f}"):
        return "n/a" if v is None else fmt.format(v) + unit

    return [
        f"sensing            {r['sensing']} (seed {r['seed']})",
        f"success            {'yes' if r['success'] else 'no'}",
        f"avg pose error     {f(r['avg_pose_error_mm'], ' mm')}",
        f"final goal dist    {f(r['final_goal_distance_mm'], ' mm')} "
        f"(horizontal {f(r['final_horizontal_error_mm'], ' mm')})",
        f"execution time     {f(r['execution_time_s'], ' s', '{:.1f}')} from first contact "
        f"at {f(r['first_contact_time_s'], ' s', '{:.1f}')}",
        f"wall time          {r['wall_time_s']:.1f} s (real-time factor "
        f"{f(r['real_time_factor'], '', '{:.2f}')})",
        f"MPPI decision      {f(r.get('decision_ms_median'), ' ms', '{:.0f}')} median",
    ]


def _hardware_trial(s, meshcat, duration, html=None):
    """Runs estimator + controller on the hardware interface in real time (no ground truth).

    Needs a running `drake-hand driver` (or `drake-hand emulate`) on the hardware config's LCM
    URL; waits for its status before the trial's clock starts.
    """
    from drake_hand.experiments.trial import run_hardware_trial, wait_for_status
    from drake_hand.hardware.config import ConfigError, load_hardware_config
    from drake_hand.station.hardware_interface import describe_status, make_drake_lcm

    if s.estimator.sensing == "fiducial":
        typer.echo("error: --sensing fiducial needs ground truth, which only the simulated "
                   "station has (use proximity or tactile with --hardware)", err=True)
        raise typer.Exit(2)
    try:
        cfg = load_hardware_config()
    except ConfigError as e:
        typer.echo(f"error: {e}", err=True)
        raise typer.Exit(2)
    lcm = make_drake_lcm(cfg)
    typer.echo(f"waiting for the driver's status on {cfg.status_channel} "
               f"({cfg.lcm_url or 'LCM default URL'}) ...")
    if not wait_for_status(lcm, cfg.status_channel, timeout=10.0):
        typer.echo("error: no hand status within 10 s: is `drake-hand driver` running?",
                   err=True)
        raise typer.Exit(1)
    r = run_hardware_trial(s, lcm, meshcat=meshcat, duration=duration, echo=typer.echo)
    station = r["parts"].station
    typer.echo(describe_status(station, station.GetMyContextFromRoot(r["sim"].context)))
    if html is not None and meshcat is not None:
        write_replay(meshcat, html)


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @app.command()
    def trial(
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: diagrams/default.yaml)."),
        sensing: Optional[Sensing] = typer.Option(None, help="Pose estimation from proximity (the paper's method), tactile (truncated ToF) or fiducial (ground truth + noise). Default: the scenario's (proximity)."),
        seed: Optional[int] = typer.Option(None, help="Seed for sensor noise, estimator and controller."),
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write metrics and time series here."),
        html: Optional[Path] = typer.Option(None, help="Write a self-contained Meshcat replay here."),
        meshcat: bool = typer.Option(False, "--meshcat", help="Serve the live viewer and print its URL."),
        hardware: bool = typer.Option(False, "--hardware", help="Run on the real hand through the LCM driver."),
        duration: Optional[float] = typer.Option(None, help="Stop after this much (simulated) time."),
    ):
        """Run the paper's task once: approach, then MPPI moves the object to the goal."""
        s = load_scenario_or_exit(scenario)
        if sensing is not None:
            s.estimator.sensing = sensing.value
        mc = None
        if html is not None or meshcat:
            from pydrake.geometry import Meshcat

            mc = Meshcat()
            typer.echo(f"meshcat: {mc.web_url()}")
        if hardware:
            _hardware_trial(s, mc, duration or 120.0, html)
            return
        from drake_hand.experiments.trial import run_trial

        result = run_trial(s, meshcat=mc, seed=seed, max_time=duration)
        for line in _summary_lines(result):
            typer.echo(line)
        write_json(json_out, result)
        if html is not None:
            write_replay(mc, html)

    @app.command()
    def experiment(
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: diagrams/default.yaml)."),
        trials: int = typer.Option(10, help="Trials per sensing mode (the paper ran 10), the first of the seed set."),
        seeds: str = typer.Option("tuning", help="tuning (seeds 0-999: for choosing anything), evaluation (from 10000: for reported results only) or A:B (seeds A..B-1; then --trials is ignored)."),
        sensing: str = typer.Option("fiducial,proximity,tactile", help="Comma-separated modes."),
        out: Path = typer.Option(Path("out/experiment"), help="Output directory (trials/, replays/, figures, table.md/csv, summary.json, index.html)."),
        replays: bool = typer.Option(True, help="Write the first trial of each mode as an HTML replay."),
        workers: int = typer.Option(1, help="Local worker processes (each builds its own Diagram)."),
        cluster: Optional[str] = typer.Option(None, help="Dask scheduler address (tcp://host:8786): run the trials on that cluster."),
        duration: Optional[float] = typer.Option(None, help="Stop each trial after this much simulated time (s); for smoke tests."),
    ):
        """The paper's experiment: trials per mode, Table I with intervals, tests, figures.

        Resumes: a trial whose result file exists for the same scenario hash and seed is not
        run again. Progress is a live bar on a terminal, a line every 5 s in a log."""
        import os

        from drake_hand.experiments.machine import machine_info, scenario_hash
        from drake_hand.experiments.progress import progress_bar
        from drake_hand.experiments.report import (
            all_comparisons, plot_results, results_csv, results_table, summarize_modes,
            tests_text, write_index)
        from drake_hand.experiments.runner import make_jobs, pending, run_jobs
        from drake_hand.experiments.seeds import SeedError, parse_seeds

        s = load_scenario_or_exit(scenario)
        modes = [m.strip() for m in sensing.split(",") if m.strip()]
        for m in modes:
            if m not in Sensing.__members__:
                typer.echo(f"error: --sensing: unknown mode {m!r} (proximity, tactile, fiducial)", err=True)
                raise typer.Exit(2)
        try:
            seed_set = parse_seeds(seeds, trials)
        except SeedError as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(2)
        if workers < 1:
            typer.echo(f"error: --workers must be >= 1, got {workers}", err=True)
            raise typer.Exit(2)
        if duration is not None and duration <= 0:
            typer.echo(f"error: --duration must be > 0, got {duration}", err=True)
            raise typer.Exit(2)
        out.mkdir(parents=True, exist_ok=True)
        jobs = make_jobs(s, modes, seed_set, out, replays=replays, max_time=duration)
        todo = len(pending(jobs))
        engine = (f"Dask cluster {cluster}" if cluster else
                  f"{workers} worker processes" if workers > 1 else "this process")
        typer.echo(f"{len(jobs)} trials ({seed_set.describe()} x {len(modes)} modes), "
                   f"{len(jobs) - todo} already done, {todo} to run on {engine}", err=True)
        if seed_set.name != "evaluation":
            typer.echo(f"note: {seed_set.name} seeds: for choosing, not for reported results "
                       "(--seeds evaluation)", err=True)
        load_before = os.getloadavg()
        bar = progress_bar(len(jobs), desc="experiment", unit="trials")
        try:
            results = run_jobs(jobs, workers=workers, cluster=cluster, progress=bar)
        finally:
            bar.close()
        machine = machine_info()
        caption = (f"{seed_set.describe()}; {machine['cpu']}, {machine['cores']} cores; "
                   f"commit {str(machine['git_commit'])[:10]}")
        table = results_table(results)
        comparisons = all_comparisons(results)
        figures = plot_results(results, out, caption=caption)
        (out / "table.md").write_text(table + "\n")
        (out / "table.csv").write_text(results_csv(results))
        test_lines = tests_text(comparisons)
        (out / "tests.md").write_text("".join(f"- {line}\n" for line in test_lines))
        replay_paths = {j.sensing: Path(j.replay_path) for j in jobs
                        if j.replay_path and Path(j.replay_path).is_file()}
        summary = {
            "scenario": str(scenario or "diagrams/default.yaml"),
            "scenario_hash": scenario_hash(s),
            "scenario_hash_by_mode": {j.sensing: j.scenario_hash for j in jobs},
            "seed_set": seed_set.name, "seeds": list(seed_set.seeds),
            "seed_set_description": seed_set.describe(),
            "modes": summarize_modes(results), "comparisons": comparisons,
            "table_markdown": table, "tests": test_lines,
            "mann_whitney_u": comparisons.get("proximity_vs_tactile", {}),
            "machine": machine, "loadavg_before": list(load_before),
            "loadavg_after": list(os.getloadavg()), "engine": engine,
            "max_time": duration,
            "figures": [p.name for p in figures],
            "replays": {k: str(v.relative_to(out)) for k, v in replay_paths.items()},
            "trials": [{k: v for k, v in r.items() if k != "series"} for r in results],
        }
        write_json(out / "summary.json", summary)
        index = write_index(out, summary, figures, replay_paths,
                            [Path(j.result_path) for j in jobs])
        typer.echo(table)
        for line in test_lines:
            typer.echo(line)
        typer.echo(f"wrote {index}")
