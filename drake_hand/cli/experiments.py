"""`drake-hand trial` (the main job) and `drake-hand experiment` (the paper's comparison)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import (
    check_number,
    check_writable,
    load_scenario_or_exit,
    write_json,
    write_replay,
)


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
    from drake_hand.hardware.config import ConfigError
    from drake_hand.scenario import load_hardware_config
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
        check_number("--seed", seed, minimum=0)
        check_number("--duration", duration, positive=True)
        check_writable("--json", json_out)
        check_writable("--html", html)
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
        trials: int = typer.Option(10, help="Trials per sensing mode (the paper ran 10)."),
        sensing: str = typer.Option("fiducial,proximity,tactile", help="Comma-separated modes."),
        out: Path = typer.Option(Path("out/experiment"), help="Output directory."),
        replays: bool = typer.Option(True, help="Write the first trial of each mode as an HTML replay."),
    ):
        """The paper's experiment: trials per mode, Table I, U tests, figures, replays."""
        from tqdm import tqdm

        from drake_hand.experiments.report import (
            plot_results,
            results_table,
            significance,
        )
        from drake_hand.experiments.trial import run_trial

        check_number("--trials", trials, minimum=1)
        check_writable("--out", out, directory=True)
        s = load_scenario_or_exit(scenario)
        modes = [m.strip() for m in sensing.split(",") if m.strip()]
        for m in modes:
            if m not in Sensing.__members__:
                typer.echo(f"error: --sensing: unknown mode {m!r} (proximity, tactile, fiducial)", err=True)
                raise typer.Exit(2)
        out.mkdir(parents=True, exist_ok=True)
        results = []
        jobs = [(m, k) for m in modes for k in range(trials)]
        for m, k in tqdm(jobs, desc="experiment", unit="trial"):
            s.estimator.sensing = m
            mc = None
            if replays and k == 0:
                from pydrake.geometry import Meshcat

                mc = Meshcat()
            r = run_trial(s, meshcat=mc, seed=k, progress=False)
            results.append(r)
            (out / f"{m}_{k:02d}.json").write_text(json.dumps(r, default=float))
            if mc is not None:
                write_replay(mc, out / f"{m}_replay.html")
        table = results_table(results)
        sig = significance(results)
        figures = plot_results(results, out)
        summary = {"table_markdown": table, "mann_whitney_u": sig,
                   "figures": [str(p) for p in figures],
                   "trials": [{k: v for k, v in r.items() if k != "series"} for r in results]}
        write_json(out / "summary.json", summary)
        typer.echo(table)
        for key, v in sig.items():
            typer.echo(f"Mann-Whitney U proximity vs tactile, {key}: U = {v['U']:.1f}, p = {v['p']:.3g}")
