"""Applying the electrostatic brakes to a simulated station: `StationSimulator`.

Drake cannot change joint locks from inside a Diagram (drake#20571), so the brakes are applied
by the runner: the simulation advances in steps of `plant.brake_update_period` (10 ms by
default, well under the controller's 200 ms period); before each step the runner reads the
station's `hand.brake_command` (through the exported `sim.brake_command` pass-through) and
locks the joints whose brake is engaged (1) and unlocks the rest. A locked joint holds its angle
exactly whatever the tendon tension (the real brakes' holding torque is taken as unlimited).
On the hardware interface there is no plant and `StationSimulator` simply advances time.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus

from drake_hand.hand.plant import JOINT_NAMES
from drake_hand.station.station import STATION_NAME, station_plant


class StationSimulator:
    """A `Simulator` of a Diagram that contains a station, applying its brake commands.

    `diagram` is either the station itself or a Diagram holding it as subsystem `hand_station`.
    """

    def __init__(self, diagram, scenario, station=None, simulator: Simulator | None = None):
        self.diagram = diagram
        self.station = station or (diagram if diagram.get_name() == STATION_NAME
                                   else diagram.GetSubsystemByName(STATION_NAME))
        self.simulator = simulator or Simulator(diagram)
        self.period = scenario.plant.brake_update_period
        self.plant = station_plant(self.station)
        self.joints = ([self.plant.GetJointByName(n) for n in JOINT_NAMES]
                       if self.plant is not None else [])
        self._brake_port = (self.station.GetOutputPort("sim.brake_command")
                            if self.plant is not None else None)
        self.brake_changes = 0

    @property
    def context(self):
        return self.simulator.get_mutable_context()

    def station_context(self):
        return self.station.GetMyMutableContextFromRoot(self.context) \
            if self.station is not self.diagram else self.context

    def plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self.context)

    def initialize(self) -> None:
        self.simulator.Initialize()
        self.apply_brakes()

    def apply_brakes(self) -> np.ndarray | None:
        """Locks/unlocks the joints per the current brake command; returns the command."""
        if self.plant is None:
            return None
        cmd = np.asarray(self._brake_port.Eval(self.station_context())) > 0.5
        pc = self.plant_context()
        for joint, on in zip(self.joints, cmd):
            if on != joint.is_locked(pc):
                (joint.Lock if on else joint.Unlock)(pc)
                self.brake_changes += 1
        return cmd

    def advance_to(self, t_final: float, callback=None) -> bool:
        """Advances to `t_final` in brake-update steps; `callback(t)` after each step.

        Returns False when the simulator's monitor ended the run first (the context then holds
        the step at which it did), else True."""
        t = self.context.get_time()
        while t < t_final - 1e-12:
            t = min(t_final, (np.floor(t / self.period + 1e-9) + 1) * self.period)
            self.apply_brakes()
            status = self.simulator.AdvanceTo(t)
            if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                return False
            if callback is not None:
                callback(t)
        return True

    def advance_with_wall_clock(self, duration: float, on_step=None, step: float = 1.0 / 30.0):
        """Keeps the Diagram's time on the wall clock for `duration` s (a hardware run):
        every `step` s calls `on_step()` (e.g. an in-process driver's step), advances to the
        wall time since the first iteration (never backwards, at most `duration`) and yields
        that time; the caller may stop early by leaving the loop."""
        wall0 = time.monotonic()
        t = 0.0
        while t < duration:
            if on_step is not None:
                on_step()
            t = min(duration, max(self.context.get_time(), time.monotonic() - wall0))
            self.advance_to(t)
            yield t
            time.sleep(max(0.0, wall0 + t + step - time.monotonic()))

