"""`drake-hand sim`: the station open loop under a scripted motor and brake sequence."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from drake_hand.cli_util import load_scenario_or_exit, write_replay


def run_sim(scenario, duration: float, meshcat=None, print_period: float = 0.5, echo=print):
    """Builds station + scripted approach, simulates `duration` s; returns the final readings."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_hand.station.brakes import StationSimulator
    from drake_hand.station.scripted import add_schedule, approach_schedule
    from drake_hand.station.station import MakeHandStation

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeHandStation(scenario, meshcat=meshcat))
    add_schedule(builder, station, *approach_schedule(scenario))
    diagram = builder.Build()
    sim = StationSimulator(diagram, scenario)
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=30.0)
    sim.initialize()
    ports = {k: station.GetOutputPort(k) for k in (
        "hand.joint_position_measured", "hand.tof_range_measured", "hand.motor_position_measured",
        "sim.object_pose")}

    def read():
        ctx = sim.station_context()
        return {k: np.array(p.Eval(ctx)) for k, p in ports.items()}

    echo(f"{'t (s)':>6} | {'joints (deg)':^41} | {'ToF ranges (mm)':^39} | object (mm)")
    next_print = 0.0

    def report(t):
        nonlocal next_print
        if t + 1e-9 >= next_print:
            r = read()
            q = " ".join(f"{v:6.1f}" for v in np.rad2deg(r["hand.joint_position_measured"]))
            z = " ".join(f"{v:4.0f}" for v in r["hand.tof_range_measured"])
            o = r["sim.object_pose"]
            echo(f"{t:6.2f} | {q} | {z} | ({o[0] * 1e3:6.1f}, {o[1] * 1e3:6.1f})")
            next_print += print_period

    report(0.0)
    sim.advance_to(duration, callback=report)
    return read()


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @app.command()
    def sim(
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML (default: diagrams/default.yaml)."),
        duration: float = typer.Option(8.0, help="Simulated time (s); the approach takes about 6.5 s."),
        html: Optional[Path] = typer.Option(None, help="Write a self-contained Meshcat replay here."),
        meshcat: bool = typer.Option(False, "--meshcat", help="Serve the live viewer and print its URL."),
    ):
        """Run the simulated station open loop: the hand closes on the object, joint by joint."""
        s = load_scenario_or_exit(scenario)
        mc = None
        if html is not None or meshcat:
            from pydrake.geometry import Meshcat

            mc = Meshcat()
            typer.echo(f"meshcat: {mc.web_url()}")
        t0 = time.perf_counter()
        run_sim(s, duration, meshcat=mc, echo=typer.echo)
        typer.echo(f"simulated {duration:.2f} s in {time.perf_counter() - t0:.2f} s wall")
        if html is not None:
            write_replay(mc, html)
