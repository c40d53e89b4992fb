"""`drake-hand bench pf` and `drake-hand bench mppi`: benchmarks that write JSON."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import (check_number, check_writable, fail,
                                   load_scenario_or_exit, write_json)


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @bench_app.command("pf")
    def pf(
        particles: int = typer.Option(1000, help="Number of particles."),
        steps: int = typer.Option(300, help="Filter steps to time."),
        json: Optional[Path] = typer.Option(None, "--json", help="Write the results here."),
        large: int = typer.Option(10000, help="Also time this many particles (0: skip)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML."),
    ):
        """Times the particle filter's sensor update and full step at the preset grasp."""
        from drake_hand.experiments.bench import bench_pf
        from drake_hand.experiments.machine import machine_info

        check_number("--particles", particles, minimum=1)
        check_number("--steps", steps, minimum=1)
        check_number("--large", large, minimum=0)
        check_writable("--json", json)
        sc = load_scenario_or_exit(scenario)
        res = bench_pf(sc, particles, steps, echo=typer.echo)
        res["targets"] = {"sensor_update_ms": 0.5, "step_ms": 2.0, "large_rate_hz": 100.0}
        if large:
            big = bench_pf(load_scenario_or_exit(scenario), large, max(20, steps // 5),
                           echo=typer.echo)
            res["large"] = big
            res["large_particles"] = large
            res["large_rate_hz"] = big["rate_hz_median"]
        res["machine"] = machine_info()
        write_json(json, res)

    @bench_app.command("mppi")
    def mppi(
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write results here."),
        repeats: int = typer.Option(5, help="Timed rounds (one decision per start grasp and design each)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (the new design; default: diagrams/default.yaml)."),
        workers: Optional[int] = typer.Option(None, help="Rollout threads per process for the scenario's design (default: the scenario's controller.workers)."),
        variant: list[str] = typer.Option([], help="NAME=FILE: also time the scenario with the YAML overrides FILE on top, in the same rounds (repeatable)."),
        fidelity: bool = typer.Option(True, help="Also compare rollouts with the station (about a minute)."),
    ):
        """Time hybrid-MPPI decisions (297 x 10) of the scenario's design against today's
        (diagrams/previous_controller.yaml), interleaved; rollout fidelity vs the station."""
        from drake_hand.experiments.bench import bench_mppi
        from drake_hand.scenario import ScenarioError, with_overrides

        check_number("--repeats", repeats, minimum=1)
        check_number("--workers", workers, minimum=1)
        check_writable("--json", json_out)
        s = load_scenario_or_exit(scenario)
        if workers is not None:
            s.controller.workers = workers
        extra = {}
        for v in variant:
            name, sep, path = v.partition("=")
            if not sep or not name or not Path(path).is_file():
                typer.echo(f"error: --variant must be NAME=FILE with an existing FILE, got {v!r}",
                           err=True)
                raise typer.Exit(2)
            try:
                extra[name] = with_overrides(s, path)
            except (ScenarioError, RuntimeError) as e:
                typer.echo(f"error: --variant {name}: {str(e).splitlines()[0]}", err=True)
                raise typer.Exit(2)
        r = bench_mppi(s, repeats=repeats, fidelity=fidelity, extra=extra, echo=typer.echo)
        for name, v in r.get("variants", {}).items():
            typer.echo(f"variant {name}: {v['decision_ms_median']:.0f} ms median "
                       f"({v['ratio_to_new']:.2f}x the new design)")
        write_json(json_out, r)

    @bench_app.command("beams")
    def beams(
        json_out: Optional[Path] = typer.Option(None, "--json", help="Write the results here."),
        tilts: str = typer.Option("30,45,60,75,90", help="Module-arc tilts (deg), comma-separated."),
        spacings: str = typer.Option("25", help="Module spacings (deg), comma-separated."),
        positions: int = typer.Option(7, help="Settled grasps per task, initial to goal."),
        seeds: str = typer.Option("0:10", help="Generalization tasks: seeds and A:B ranges, comma-separated (tuning seeds only), or none."),
        follows: bool = typer.Option(True, help="Also each layout's own preset grasp (settled)."),
        closed_loop_seeds: str = typer.Option("none", help="A:B: also the grasps of closed loops (true pose) on the default task, one per seed."),
        closed_loop_generalization: bool = typer.Option(False, help="Also one closed loop per generalization task."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (its task is the default task)."),
    ):
        """Fraction of the 8 ToF beams that end on the object (and where the others end) at
        grasps along the task and generalization tasks, per fingertip module layout."""
        from drake_hand.experiments.beam_study import beam_study
        from drake_hand.experiments.machine import machine_info
        from drake_hand.scenario import ScenarioError

        def floats(option, text):
            try:
                return [float(v) for v in text.split(",") if v.strip()]
            except ValueError:
                fail(f"{option} = {text!r}: must be comma-separated numbers")

        def seed_range(option, text):
            """'none', or comma-separated seeds and A:B ranges, tuning seeds only."""
            if text.strip() == "none":
                return []
            from drake_hand.experiments.seeds import TUNING, SeedError, parse_seeds

            out = []
            for item in text.split(","):
                try:
                    out += ([int(item)] if item.strip().isdigit()
                            else list(parse_seeds(item, 1).seeds))
                except SeedError:
                    fail(f"{option} = {text!r}: must be none, or seeds and A:B ranges, "
                         "comma-separated")
            if not all(k in TUNING for k in out):
                fail(f"{option} = {text!r}: a study chooses a layout, so tuning seeds (0-999) only")
            return out

        check_number("--positions", positions, minimum=2)
        check_writable("--json", json_out)
        t, sp = floats("--tilts", tilts), floats("--spacings", spacings)
        if not t or not sp:
            fail("--tilts and --spacings need at least one value each")
        gen, cl = seed_range("--seeds", seeds), seed_range("--closed-loop-seeds", closed_loop_seeds)
        sc = load_scenario_or_exit(scenario)
        try:
            res = beam_study(sc, tilts=t, spacings=sp, positions=positions, seeds=gen,
                             follows=follows, closed_loop_seeds=cl,
                             closed_loop_generalization=closed_loop_generalization,
                             echo=typer.echo)
        except ScenarioError as e:
            fail(str(e))
        res["machine"] = machine_info()
        for key, v in res["summary"].items():
            a = v["all"]
            typer.echo(f"{key}: on object {a['object']:.2f}, palm {a['palm']:.2f}, other finger "
                       f"{a['other_finger']:.2f}, own finger {a['own_finger']:.2f}, "
                       f"nothing {a['nothing']:.2f} ({a['grasps']} grasps)")
        write_json(json_out, res)
