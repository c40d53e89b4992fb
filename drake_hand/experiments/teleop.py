"""`drake-hand teleop`: Meshcat sliders for the two motors and the six brakes.

The pattern of Drake's ``joint_teleop.py``: ``MeshcatTeleop`` (a LeafSystem) reads the sliders
(``Meshcat.GetSliderValue``) into ``hand.motor_position_command`` (2, rad) and
``hand.brake_command`` (6, 0/1 sliders, 1 = engaged); a "Stop teleop" button
(``GetButtonClicks``) ends the run, as do Ctrl-C and ``--duration``. On the simulated station
the hand, object, goal and live beams are drawn by the station's own Meshcat layers; with
``--hardware`` the interface draws the hand at the measured joint angles with the measured beams
(``MeasuredHandVisualizer``) and the console shows the status (stale / faults). Runs in real time
(``Simulator.set_target_realtime_rate(1.0)``). Meshcat is used from the calling thread only.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from drake_hand.hand.plant import JOINT_NAMES
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.hardware_interface import describe_status
from drake_hand.station.station import MakeHandStation, connect_commands

MOTOR_SLIDERS = ("left motor (rad)", "right motor (rad)")
BRAKE_SLIDERS = tuple(f"brake {n} (1 = on)" for n in JOINT_NAMES)
STOP_BUTTON = "Stop teleop"


class MeshcatTeleop(LeafSystem):
    """Outputs ``motor_position_command`` (2) and ``brake_command`` (6) from Meshcat sliders;
    the motor sliders span ``motor_limits`` (rad, the scenario's servo.position_limits)."""

    def __init__(self, meshcat, motor_limits, initial_motor=(0.0, 0.0),
                 initial_brakes=(1,) * 6, motor_step: float = 0.01):
        super().__init__()
        self._meshcat = meshcat
        lo, hi = motor_limits
        for name, v in zip(MOTOR_SLIDERS, initial_motor):
            meshcat.AddSlider(name, lo, hi, motor_step, float(v))
        for name, v in zip(BRAKE_SLIDERS, initial_brakes):
            meshcat.AddSlider(name, 0.0, 1.0, 1.0, float(v))
        meshcat.AddButton(STOP_BUTTON)
        self.DeclareVectorOutputPort("motor_position_command", 2, self._calc_motor)
        self.DeclareVectorOutputPort("brake_command", 6, self._calc_brakes)

    def _calc_motor(self, context, out: BasicVector):
        out.SetFromVector([self._meshcat.GetSliderValue(n) for n in MOTOR_SLIDERS])

    def _calc_brakes(self, context, out: BasicVector):
        out.SetFromVector([1.0 if self._meshcat.GetSliderValue(n) > 0.5 else 0.0
                           for n in BRAKE_SLIDERS])

    def stop_requested(self) -> bool:
        return self._meshcat.GetButtonClicks(STOP_BUTTON) > 0

    def remove(self) -> None:
        for n in MOTOR_SLIDERS + BRAKE_SLIDERS:
            self._meshcat.DeleteSlider(n)
        self._meshcat.DeleteButton(STOP_BUTTON)


def build_teleop(scenario, meshcat, hardware: bool = False, lcm=None, hardware_config=None):
    """(diagram, station, teleop) with the sliders wired to the station's hand.* inputs."""
    b = DiagramBuilder()
    station = b.AddSystem(MakeHandStation(scenario, meshcat=meshcat, hardware=hardware, lcm=lcm,
                                          hardware_config=hardware_config))
    teleop = b.AddNamedSystem("meshcat_teleop", MeshcatTeleop(
        meshcat, motor_limits=tuple(scenario.servo.position_limits)))
    connect_commands(b, station, teleop.GetOutputPort("motor_position_command"),
                     teleop.GetOutputPort("brake_command"))
    return b.Build(), station, teleop


def run_teleop(scenario, meshcat, hardware: bool = False, duration: float | None = None,
               lcm=None, hardware_config=None, realtime_rate: float = 1.0,
               print_period: float = 1.0, echo=print, on_step=None, chunk: float = 0.05):
    """Runs until the Stop button, Ctrl-C or ``duration`` (simulated s). ``on_step(t)`` is called
    between chunks (e.g. to step an in-process driver). Returns the last readings (dict)."""
    diagram, station, teleop = build_teleop(scenario, meshcat, hardware, lcm, hardware_config)
    sim = StationSimulator(diagram, scenario)
    sim.simulator.set_target_realtime_rate(realtime_rate)
    sim.initialize()
    names = ["hand.joint_position_measured", "hand.motor_position_measured",
             "hand.tof_range_measured"]

    def read():
        ctx = sim.station_context()
        return {n: np.array(station.GetOutputPort(n).Eval(ctx)) for n in names}

    echo(f"teleop on the {'hardware' if hardware else 'simulated'} station: {meshcat.web_url()}"
         f" (sliders: motors, brakes; '{STOP_BUTTON}' or Ctrl-C ends)")
    next_print = 0.0
    t = 0.0
    try:
        while duration is None or t < duration - 1e-9:
            if teleop.stop_requested():
                echo("stop button pressed")
                break
            t = sim.context.get_time() + chunk
            if duration is not None:
                t = min(t, duration)
            sim.advance_to(t)
            if on_step is not None:
                on_step(t)
            if t + 1e-9 >= next_print:
                next_print += print_period
                r = read()
                line = (f"t {t:6.2f} s | joints (deg) "
                        + " ".join(f"{v:5.1f}" for v in np.rad2deg(r[names[0]]))
                        + " | motors (rad) " + " ".join(f"{v:5.2f}" for v in r[names[1]])
                        + " | ToF (mm) " + " ".join(f"{v:3.0f}" for v in r[names[2]]))
                if hardware:
                    line += " | " + describe_status(station, sim.station_context())
                echo(line)
    except KeyboardInterrupt:
        pass
    out = read()
    out["time"] = sim.context.get_time()
    out["station"], out["context"] = station, sim.station_context()
    return out
