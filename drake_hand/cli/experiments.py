"""`drake-hand trial` (the main job) and `drake-hand experiment` (the paper's comparison)."""

from __future__ import annotations

import statistics
from enum import Enum
from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import (
    check_number,
    check_writable,
    fail,
    load_scenario_or_exit,
    write_json,
    write_replay,
)
from drake_hand.scheduling import SIMULATION_NICE


class Sensing(str, Enum):
    proximity = "proximity"
    tactile = "tactile"
    fiducial = "fiducial"


def _summary_lines(r: dict) -> list[str]:
    def f(v, unit, fmt="{:.2f}"):
        return "n/a" if v is None else fmt.format(v) + unit

    return [
        f"sensing            {r['sensing']} (seed {r['seed']}, {r.get('seed_set', '?')})",
        f"success            {'yes' if r['success'] else 'no'}",
        f"avg pose error     {f(r['avg_pose_error_mm'], ' mm')}",
        f"error / spread     {f(r.get('error_to_spread_median'), '')} median (0.83 when the "
        f"spread covers the error), {f(r.get('error_outside_99_fraction'), '', '{:.0%}')} of "
        f"samples outside the 99 % ellipse; at first contact "
        f"{f(r.get('error_to_spread_at_contact'), '', '{:.1f}')}",
        f"final goal dist    {f(r['final_goal_distance_mm'], ' mm')} "
        f"(horizontal {f(r['final_horizontal_error_mm'], ' mm')})",
        f"execution time     {f(r['execution_time_s'], ' s', '{:.1f}')} from first contact "
        f"at {f(r['first_contact_time_s'], ' s', '{:.1f}')}",
        f"wall time          {r['wall_time_s']:.1f} s (real-time factor "
        f"{f(r['real_time_factor'], '', '{:.2f}')})",
        f"MPPI decision      {f(r.get('decision_ms_median'), ' ms', '{:.0f}')} median, "
        f"{f(r.get('decision_ms_p95'), ' ms', '{:.0f}')} p95; "
        f"{r.get('late_decisions', 0)} longer than the control period"
        + (f"; decisions {r['decisions']}, late at {r.get('late_periods', 0)} period boundaries"
           if r.get("decisions", "inline") != "inline" else "")
        + (f"; {r['cut_decisions']} of {r['mppi_decisions']} cut short at the deadline "
           f"(fewest samples {r['samples_used_min']})" if r.get("cut_decisions") else ""),
    ] + ([f"simulated clock    behind the wall clock by {r['realtime_lag_ms_p95']:.0f} ms p95, "
          f"{r['realtime_lag_ms_max']:.0f} ms at most"]
         if r.get("realtime_lag_ms_p95") is not None else [])


def _hardware_trial(s, meshcat, duration, html=None, seed=None):
    """Runs estimator + controller on the hardware interface in real time (no ground truth).

    Needs a running `drake-hand driver` (or `drake-hand emulate`) on the hardware config's LCM
    URL; waits for its status before the trial's clock starts.
    """
    from drake_hand.experiments.trial import run_hardware_trial
    from drake_hand.hardware.config import ConfigError
    from drake_hand.scenario import load_hardware_config
    from drake_hand.station.hardware_interface import (describe_status, make_drake_lcm,
                                                       wait_for_status)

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
    r = run_hardware_trial(s, lcm, meshcat=meshcat, duration=duration, echo=typer.echo,
                           seed=seed)
    station = r["parts"].station
    typer.echo(describe_status(station, station.GetMyContextFromRoot(r["sim"].context)))
    if html is not None and meshcat is not None:
        write_replay(meshcat, html)


def _emulated_trial(s, duration, json_out=None, physics_nice=0, seed=None):
    """`trial --hardware --emulated`: the hardware path end to end with no hand, in the world
    that trial `seed` draws."""
    import tempfile

    from drake_hand.experiments.trial import run_emulated_hardware_trial

    with tempfile.TemporaryDirectory() as d:
        r = run_emulated_hardware_trial(s, Path(d), duration=duration, echo=typer.echo,
                                        physics_nice=physics_nice, seed=seed)
    decisions = [row[2] for row in r["controller"] if row[1] == 2 and row[2] > 0]
    typer.echo(f"success            {'yes' if r['success'] else 'no'} (emulator's physics: "
               f"{r['goal_distance_mm']:.1f} mm from the goal, {r['progress_mm']:.1f} mm "
               f"closer than at the start)")
    typer.echo(f"time               {r['time']:.1f} s of wall clock, contact at "
               f"{r['t_contact']:.1f} s; {r['late_periods']} periods at which a decision was "
               f"late; {r['cut_decisions']} of {r['mppi_decisions']} decisions cut short at the "
               f"deadline (fewest samples {r['samples_used_min']})")
    if decisions:
        typer.echo(f"MPPI decision      {statistics.median(decisions):.0f} ms median (as reported "
                   f"every 0.5 s)")
    write_json(json_out, {k: v for k, v in r.items() if k not in ("parts", "sim")})


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    _register_report(app)
    _register_compare(app)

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
        realtime: bool = typer.Option(False, "--realtime", help="Pace the simulation by the wall clock with the controller on its own schedule, as on the hand (late decisions are counted)."),
        decisions: Optional[str] = typer.Option(None, help="Where MPPI decisions run: inline (simulated time waits for each), concurrent (in a worker thread while the simulation advances; the same results), realtime (never waited for). Default: realtime with --realtime, else inline."),
        simulation_nice: int = typer.Option(SIMULATION_NICE, help="With --realtime: raise the nice value of the thread that runs the simulated station and the estimator by this much once the rollout helpers run, so the helpers get the cores first; with --hardware --emulated, of the emulator's physics thread (docs/controller.md; 0: equal priorities)."),
        emulated: bool = typer.Option(False, "--emulated", help="With --hardware: no hand; emulated servos and board (moved by the simulated station) and the driver in this process on LCM memq://. Ends on success, judged by the emulator's physics."),
        calibration: Optional[Path] = typer.Option(None, help="A ToF calibration (`drake-hand calibrate --out`): its estimator.tof_offset_mm and estimator.cone_half_angle_deg on top of the scenario."),
        scenario_text: Optional[str] = typer.Option(None, help=SCENARIO_TEXT_HELP),
    ):
        """Run the paper's task once: approach, then MPPI moves the object to the goal."""
        check_number("--seed", seed, minimum=0)
        check_number("--duration", duration, positive=True)
        check_number("--simulation-nice", simulation_nice, minimum=0)
        check_writable("--json", json_out)
        check_writable("--html", html)
        s = load_scenario_or_exit(scenario, scenario_text, calibration=calibration)
        if sensing is not None:
            s.estimator.sensing = sensing.value
        from drake_hand.control.controller import DECISION_MODES

        if decisions is not None and decisions not in DECISION_MODES:
            fail(f"--decisions must be one of {', '.join(DECISION_MODES)}, got {decisions!r}")
        background = decisions in ("concurrent", "realtime") or (
            decisions is None and (realtime or hardware))
        if background and s.controller.latency != "next_period":
            fail(f"controller.latency = {s.controller.latency!r} cannot run with decisions off "
                 f"the simulation's clock (--realtime, --hardware, --decisions); use next_period")
        if emulated and not hardware:
            fail("--emulated needs --hardware")
        if hardware and s.estimator.sensing == "fiducial":
            fail("--sensing fiducial needs ground truth, which only the simulated station has "
                 "(use proximity or tactile with --hardware)")
        mc = None
        if html is not None or meshcat:
            from pydrake.geometry import Meshcat

            mc = Meshcat()
            typer.echo(f"meshcat: {mc.web_url()}")
        if hardware and emulated:
            _emulated_trial(s, duration or 120.0, json_out, physics_nice=simulation_nice,
                            seed=seed)
            return
        if hardware:
            _hardware_trial(s, mc, duration or 120.0, html, seed=seed)
            return
        from drake_hand.experiments.trial import run_trial

        result = run_trial(s, meshcat=mc, seed=seed, max_time=duration, realtime=realtime,
                           decisions=decisions,
                           simulation_nice=simulation_nice if realtime else 0)
        for line in _summary_lines(result):
            typer.echo(line)
        write_json(json_out, result)
        if html is not None:
            write_replay(mc, html, result)

    @app.command()
    def experiment(
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: diagrams/default.yaml)."),
        trials: int = typer.Option(10, help="Trials per sensing mode (the paper ran 10), the first of the seed set."),
        seeds: str = typer.Option("tuning", help=SEEDS_HELP),
        sensing: str = typer.Option("fiducial,proximity,tactile", help="Comma-separated modes."),
        out: Path = typer.Option(Path("out/experiment"), help="Output directory (trials/, replays/, figures, table.md/csv, tests.md, summary.json, index.html)."),
        replays: bool = typer.Option(True, help="Write the first trial of each mode as an HTML replay."),
        workers: int = typer.Option(1, help="Local worker processes (each builds its own Diagram)."),
        cluster: Optional[str] = typer.Option(None, help="Dask scheduler address (tcp://host:8786): run the trials on that cluster."),
        duration: Optional[float] = typer.Option(None, help="Stop each trial after this much simulated time (s); for smoke tests."),
        scenario_text: Optional[str] = typer.Option(None, help=SCENARIO_TEXT_HELP),
    ):
        """The paper's experiment: trials per mode, Table I with intervals, tests, figures.

        Resumes: a trial whose result file exists for the same scenario hash and seed is not
        run again. Progress is a live bar on a terminal, a line every 5 s in a log."""
        from drake_hand.experiments.runner import make_jobs

        check_number("--trials", trials, minimum=1)
        check_writable("--out", out, directory=True)
        s = load_scenario_or_exit(scenario, scenario_text)
        modes, seed_set = _check_run_options(sensing, seeds, trials, workers, duration)
        out.mkdir(parents=True, exist_ok=True)
        jobs = make_jobs(s, modes, seed_set, out, replays=replays, max_time=duration)
        _run_and_report(jobs, s, seed_set, modes, out, workers, cluster, duration,
                        _label(scenario or "diagrams/default.yaml", scenario_text), "experiment",
                        goal_xy=s.object.goal_xy)

    @app.command()
    def generalize(
        scenario: Optional[Path] = typer.Option(None, help="Base scenario YAML (default: diagrams/realistic.yaml, a world that differs from the models)."),
        ranges: Optional[Path] = typer.Option(None, help="YAML of GeneralizationRanges fields (default: the ranges in drake_hand/experiments/generalization.py)."),
        trials: int = typer.Option(20, help="Objects and tasks (one per seed) per sensing mode."),
        seeds: str = typer.Option("tuning", help=SEEDS_HELP),
        sensing: str = typer.Option("proximity", help="Comma-separated modes."),
        shapes: str = typer.Option("box,cylinder", help="Comma-separated shapes to run (box, cylinder): a seed whose drawn object is of another shape is skipped."),
        out: Path = typer.Option(Path("out/generalization"), help="Output directory (as `experiment`)."),
        replays: bool = typer.Option(True, help="Write the first trial of each mode as an HTML replay."),
        workers: int = typer.Option(1, help="Local worker processes."),
        cluster: Optional[str] = typer.Option(None, help="Dask scheduler address."),
        duration: Optional[float] = typer.Option(None, help="Stop each trial after this much simulated time (s)."),
        scenario_text: Optional[str] = typer.Option(None, help=SCENARIO_TEXT_HELP),
    ):
        """The generalization benchmark: an object (cylinder or box), its mass, a start and a
        goal drawn per seed from stated ranges; success with its interval, pose error, and
        where failures come from (estimate lost, controller stalled)."""
        from drake_hand.experiments.generalization import (
            SHAPES,
            load_ranges,
            make_generalization_jobs,
        )
        from drake_hand.scenario import ScenarioError, default_scenario_path

        shape_set = tuple(x.strip() for x in shapes.split(","))
        if any(x not in SHAPES for x in shape_set):
            fail(f"--shapes = {shapes!r}: each must be one of {', '.join(SHAPES)}")

        base_path = scenario or default_scenario_path().parent / "realistic.yaml"
        s = load_scenario_or_exit(base_path, scenario_text)
        try:
            r = load_ranges(ranges)
        except ScenarioError as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(2)
        modes, seed_set = _check_run_options(sensing, seeds, trials, workers, duration)
        out.mkdir(parents=True, exist_ok=True)
        try:
            jobs = make_generalization_jobs(s, r, modes, seed_set, out, replays=replays,
                                            max_time=duration, shapes=shape_set)
        except ScenarioError as e:
            typer.echo(f"error: a drawn task is invalid: {e} (check --ranges)", err=True)
            raise typer.Exit(2)
        _run_and_report(jobs, s, seed_set, modes, out, workers, cluster, duration,
                        _label(base_path, scenario_text), "generalization benchmark")


def _register_report(app: typer.Typer) -> None:
    @app.command()
    def report(
        out: Path = typer.Argument(..., help="An experiment's output directory (with trials/)."),
        scenario: Optional[Path] = typer.Option(None, help="The experiment's scenario: its goal stands in for trial files that do not record theirs."),
    ):
        """Rebuild an experiment's table, tests, figures and index from its trial files."""
        from drake_hand.experiments.report import rebuild_report

        goal = load_scenario_or_exit(scenario).object.goal_xy if scenario else None
        try:
            summary = rebuild_report(out, goal_xy=goal)
        except FileNotFoundError as e:
            typer.echo(f"error: {e}", err=True)
            raise typer.Exit(2)
        typer.echo(summary["table_markdown"])
        for line in summary["tests"]:
            typer.echo(line)
        typer.echo(f"wrote {out / 'index.html'}")


def _register_compare(app: typer.Typer) -> None:
    @app.command()
    def compare(
        a: Path = typer.Argument(..., help="An experiment's --out directory (with trials/)."),
        b: Path = typer.Argument(..., help="Another one, to compare with A seed by seed."),
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write the results here."),
        sensing: str = typer.Option("proximity", help="The sensing mode to pair."),
        sensing_b: Optional[str] = typer.Option(None, help="B's sensing mode, when it is not A's (two modes on the same seeds; A and B may be one directory)."),
    ):
        """Two experiments paired by seed: successes (McNemar's exact test), pose error, goal
        distance and execution time (Wilcoxon signed-rank), failure causes, beams on the
        object."""
        from drake_hand.experiments.paired import paired_trials, summary_lines

        for name, d in (("A", a), ("B", b)):
            if not (Path(d) / "trials").is_dir():
                fail(f"{name} = {str(d)!r}: no trials/ folder (an experiment's --out)")
        for flag, mode in (("--sensing", sensing), ("--sensing-b", sensing_b)):
            if mode is not None and mode not in Sensing.__members__:
                fail(f"{flag}: unknown mode {mode!r} (proximity, tactile, fiducial)")
        check_writable("--json", json_out)
        r = paired_trials(a, b, sensing, sensing_b)
        if not r["seeds"]:
            fail(f"A's {sensing} and B's {r['sensing_b']} trials share no seed")
        for line in summary_lines(r):
            typer.echo(line)
        write_json(json_out, r)


SCENARIO_TEXT_HELP = ("YAML text of scenario fields on top of the scenario file, as Drake's "
                      "hardware_sim --scenario_text, e.g. '{estimator: {still_contact_mm: 4}}'; "
                      "checked like a file (trial files record the merged scenario's hash, summary.json the text).")
SEEDS_HELP = ("tuning (seeds 0-999: for choosing anything), evaluation (from 10000: for "
              "reported results only), A:B (seeds A..B-1) or A,B,... (those seeds); with A:B or a "
              "list --trials is ignored.")


def _check_run_options(sensing, seeds, trials, workers, duration):
    """(modes, SeedSet), or a one-line error naming the option and exit 2."""
    from drake_hand.experiments.seeds import SeedError, parse_seeds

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
    return modes, seed_set


def _label(scenario, scenario_text: str | None) -> str:
    """How a run names its scenario: the file, and the text on top of it if any."""
    return f"{scenario} + {scenario_text}" if scenario_text else str(scenario)


def _run_and_report(jobs, scenario, seed_set, modes, out, workers, cluster, duration,
                    label, title, goal_xy=None):
    import os

    from drake_hand.experiments.machine import scenario_hash
    from drake_hand.experiments.progress import progress_bar
    from drake_hand.experiments.report import write_report
    from drake_hand.experiments.runner import error_path, pending, run_jobs

    todo = len(pending(jobs))
    engine = (f"Dask cluster {cluster}" if cluster else
              f"{workers} worker processes" if workers > 1 else "this process")
    typer.echo(f"{len(jobs)} trials ({seed_set.describe()} x {len(modes)} modes), "
               f"{len(jobs) - todo} already done, {todo} to run on {engine}", err=True)
    if seed_set.name != "evaluation":
        typer.echo(f"note: {seed_set.name} seeds: for choosing, not for reported results "
                   "(--seeds evaluation)", err=True)
    load_before = os.getloadavg()
    bar = progress_bar(len(jobs), desc=title.split()[0], unit="trials")
    try:
        results = run_jobs(jobs, workers=workers, cluster=cluster, progress=bar)
    finally:
        bar.close()
    raised = [j for j in jobs if not Path(j.result_path).is_file()]
    for j in raised:
        what = error_path(j).read_text().splitlines()[0] if error_path(j).is_file() \
            else "no result"
        typer.echo(f"error: trial {j.sensing} seed {j.seed} raised {what} (traceback in "
                   f"{error_path(j)}; a rerun retries it)", err=True)
    jobs = [j for j in jobs if Path(j.result_path).is_file()]
    if not jobs:
        raise typer.Exit(1)
    summary = write_report(out, jobs, results, seed_set, label, scenario_hash(scenario),
                           engine, load_before, max_time=duration, title=title,
                           goal_xy=goal_xy)
    typer.echo(summary["table_markdown"])
    if summary.get("table_by_shape_markdown"):
        typer.echo(summary["table_by_shape_markdown"])
    for line in summary["tests"]:
        typer.echo(line)
    for mode, text in summary["outcomes"].items():
        typer.echo(f"{mode} outcomes: {text}")
    typer.echo(f"wrote {out / 'index.html'}")
    if raised:
        typer.echo(f"error: {len(raised)} of {len(raised) + len(jobs)} trials raised; the report "
                   "covers the others", err=True)
        raise typer.Exit(1)
