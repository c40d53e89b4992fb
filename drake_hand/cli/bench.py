"""`drake-hand bench pf` and `drake-hand bench mppi`: benchmarks that write JSON."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import check_number, check_writable, load_scenario_or_exit, write_json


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
        repeats: int = typer.Option(5, help="Timed decisions."),
        workers: Optional[int] = typer.Option(None, help="Rollout threads (default: scenario)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML."),
        rollout_time_step: Optional[float] = typer.Option(
            None, help="Rollout plant time step (s; default: the scenario's)."),
    ):
        """Time one hybrid-MPPI decision (297 x 10) from a mid-task grasp; rollout fidelity."""
        from drake_hand.experiments.bench import bench_mppi

        check_number("--repeats", repeats, minimum=1)
        check_number("--workers", workers, minimum=1)
        check_number("--rollout-time-step", rollout_time_step, positive=True)
        check_writable("--json", json_out)
        s = load_scenario_or_exit(scenario)
        if rollout_time_step is not None:
            s.controller.rollout_time_step = rollout_time_step
        r = bench_mppi(s, repeats=repeats, workers=workers)
        typer.echo(f"decision median {r['decision_ms_median']:.0f} ms, p95 "
                   f"{r['decision_ms_p95']:.0f} ms ({r['samples']} x {r['horizon']}, "
                   f"dt {r['rollout_time_step_s']} s, {r['workers']} workers); rollout vs "
                   f"station displacement error median "
                   f"{r['rollout_displacement_error_mm_median']:.1f} mm")
        write_json(json_out, r)
