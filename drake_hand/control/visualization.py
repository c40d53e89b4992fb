"""Meshcat layer of the controller: which joints are free.

A small sphere sits on every finger joint (at the measured angles): magenta where the joint is
free (brake released), dark grey where it is braked. In the MPPI phase the free joints are the
chosen configuration's (`ControllerDiagnostics.config`, rollout.BRAKE_CONFIGS); before it they are
the ones the controller's `brake_command` releases (when that input is connected; otherwise
nothing is highlighted).

Everything is set with `time_in_recording` (SetTransform / SetProperty("visible")), so
`Meshcat.StaticHtml()` replays animate it. Cost per publish: one forward kinematics of a
hand-only plant and 12 Meshcat messages.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from drake_hand.control.controller import PHASE_MPPI, ControllerDiagnostics
from drake_hand.control.rollout import BRAKE_CONFIGS
from drake_hand.hand.plant import JOINT_NAMES, make_hand_plant
from drake_hand.scenario import Scenario

__all__ = ["ControllerVisualizer", "add_controller_visualization", "FREE_JOINT_RGBA",
           "BRAKED_JOINT_RGBA"]

FREE_JOINT_RGBA = Rgba(0.9, 0.1, 0.9, 1.0)
BRAKED_JOINT_RGBA = Rgba(0.25, 0.25, 0.25, 0.9)


class ControllerVisualizer(LeafSystem):
    """Inputs `diagnostics` (abstract `ControllerDiagnostics`), `joint_position_measured` (6) and the
    optional `brake_command` (6)."""

    def __init__(self, meshcat, scenario: Scenario, period: float = 1.0 / 15.0,
                 prefix: str = "/drake/controller", radius: float = 0.005,
                 z: float = 0.085):
        super().__init__()
        self._meshcat = meshcat
        self._prefix = prefix
        self._z = float(z)  # above the hand (plane z = 70 mm), so the top-down view shows them
        plant, _, handles, _ = make_hand_plant(scenario, with_object=False, with_table=False)
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch for FK only
        self._frames = [plant.GetJointByName(n).frame_on_child() for n in JOINT_NAMES]
        self._q_index = handles.joint_q_index
        self.DeclareAbstractInputPort("diagnostics",
                                      AbstractValue.Make(ControllerDiagnostics()))
        self.DeclareVectorInputPort("joint_position_measured", 6)
        self.DeclareVectorInputPort("brake_command", 6)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)
        for k, name in enumerate(JOINT_NAMES):
            meshcat.SetObject(f"{prefix}/free/{name}", Sphere(radius), FREE_JOINT_RGBA)
            meshcat.SetObject(f"{prefix}/braked/{name}", Sphere(0.7 * radius), BRAKED_JOINT_RGBA)
        self._names = list(JOINT_NAMES)

    def joint_positions(self, q6) -> np.ndarray:
        """(6, 2): the joints' axes (x, y) in W at finger angles `q6`."""
        q = self._plant.GetPositions(self._plant_context)
        q[self._q_index] = q6
        self._plant.SetPositions(self._plant_context, q)
        return np.array([f.CalcPoseInWorld(self._plant_context).translation()[:2]
                         for f in self._frames])

    def free_joints(self, context) -> np.ndarray | None:
        """(6,) bool, True = free; None when unknown (approach without `brake_command`)."""
        diag = self.get_input_port(0).Eval(context)
        if diag.phase == PHASE_MPPI:
            k = diag.config
            if 0 <= k < len(BRAKE_CONFIGS):
                return BRAKE_CONFIGS[k] < 0.5
        if self.get_input_port(2).HasValue(context):
            return np.asarray(self.get_input_port(2).Eval(context)) < 0.5
        return None

    def _draw(self, context):
        t = context.get_time()
        m = self._meshcat
        xy = self.joint_positions(self.get_input_port(1).Eval(context))
        free = self.free_joints(context)
        for k, name in enumerate(self._names):
            X = RigidTransform([xy[k, 0], xy[k, 1], self._z])
            f = bool(free[k]) if free is not None else False
            for kind, vis in (("free", f), ("braked", not f)):
                path = f"{self._prefix}/{kind}/{name}"
                m.SetTransform(path, X, t)
                m.SetProperty(path, "visible", vis, t)


def add_controller_visualization(builder, controller, station, meshcat, scenario: Scenario,
                                 **kwargs) -> ControllerVisualizer:
    """Adds a `ControllerVisualizer` ("controller_visualizer") fed by `controller`'s
    `diagnostics` and `brake_command` and `station`'s `hand.joint_position_measured`."""
    vis = builder.AddNamedSystem("controller_visualizer",
                                 ControllerVisualizer(meshcat, scenario, **kwargs))
    builder.Connect(controller.GetOutputPort("diagnostics"), vis.GetInputPort("diagnostics"))
    builder.Connect(controller.GetOutputPort("brake_command"), vis.GetInputPort("brake_command"))
    builder.Connect(station.GetOutputPort("hand.joint_position_measured"),
                    vis.GetInputPort("joint_position_measured"))
    return vis
