"""Open-loop motor and brake schedules for the station (`drake-hand sim`, tests, bring-up)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_hand.hand.grasp import brake_sequence_to, preset_grasp, stage_durations
from drake_hand.scenario import Scenario
from drake_hand.station.station import connect_commands


def schedule_source(times, values) -> TrajectorySource:
    """A zero-order-hold source: values[k] (n,) from times[k] until times[k+1]."""
    times = np.asarray(times, float)
    values = np.asarray(values, float).T  # (n, K)
    if len(times) == 1:  # ZeroOrderHold needs two breaks
        times = np.array([times[0], times[0] + 1.0])
        values = np.hstack([values, values])
    else:
        times = np.append(times, times[-1] + 1.0)
        values = np.hstack([values, values[:, -1:]])
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, values))


def approach_schedule(scenario: Scenario, start: float = 0.2):
    """(times, motor (K,2), brakes (K,6)) that bring the hand from zero to the preset grasp,
    one joint per finger at a time, then hold it with every brake engaged."""
    steps = brake_sequence_to(scenario, preset_grasp(scenario))
    times = [0.0]
    motors = [np.zeros(2)]
    brakes = [np.ones(6)]
    t = start
    for (m, b), d in zip(steps, stage_durations(scenario, steps)):
        times.append(t)
        motors.append(m)
        brakes.append(b)
        t += d
    times.append(t)
    motors.append(steps[-1][0])
    brakes.append(np.ones(6))
    return np.array(times), np.array(motors), np.array(brakes)


def add_schedule(builder: DiagramBuilder, station, times, motors, brakes):
    """Connects ZOH sources for the schedule to the station's `hand.*` inputs."""
    m = builder.AddNamedSystem("scripted_motor_command", schedule_source(times, motors))
    b = builder.AddNamedSystem("scripted_brake_command", schedule_source(times, brakes))
    connect_commands(builder, station, m.get_output_port(), b.get_output_port())
    return m, b
