"""`drake-hand sim`: the station open loop under a scripted motor and brake sequence."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from drake_hand.cli.common import check_number, check_writable, load_scenario_or_exit, write_replay


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @app.command()
    def sim(
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: diagrams/default.yaml)."),
        duration: float = typer.Option(8.0, help="Simulated time (s); the approach takes about 6.5 s."),
        html: Optional[Path] = typer.Option(None, help="Write a self-contained Meshcat replay here."),
        meshcat: bool = typer.Option(False, "--meshcat", help="Serve the live viewer and print its URL."),
    ):
        """Run the simulated station open loop: the hand closes on the object, joint by joint."""
        check_number("--duration", duration, positive=True)
        check_writable("--html", html)
        s = load_scenario_or_exit(scenario)
        mc = None
        if html is not None or meshcat:
            from pydrake.geometry import Meshcat

            mc = Meshcat()
            typer.echo(f"meshcat: {mc.web_url()}")
        t0 = time.perf_counter()
        from drake_hand.experiments.open_loop import run_sim

        run_sim(s, duration, meshcat=mc, echo=typer.echo)
        typer.echo(f"simulated {duration:.2f} s in {time.perf_counter() - t0:.2f} s wall")
        if html is not None:
            write_replay(mc, html)
