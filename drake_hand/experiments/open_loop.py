"""The station open loop: the scripted approach (station/scripted.py), printed as it runs."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_hand.station.brakes import StationSimulator
from drake_hand.station.scripted import add_schedule, approach_schedule
from drake_hand.station.station import MakeHandStation


def run_sim(scenario, duration: float, meshcat=None, print_period: float = 0.5, echo=print):
    """Builds station + scripted approach, simulates `duration` s; returns the final readings."""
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
