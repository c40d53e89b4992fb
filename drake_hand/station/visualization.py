"""Meshcat layers of the station: hand and object, goal, ToF beams, contacts, top-down camera.

Everything drawn here goes through Drake's own `Meshcat`, and everything that moves is set with
`time_in_recording`, so that a headless run's `Meshcat.StaticHtml()` replay animates it.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem

from drake_hand.hand.models import object_geometry, object_half_height
from drake_hand.hand.plant import add_hand_plant
from drake_hand.scenario import Scenario
from drake_hand.sensing.beams import BeamGeometry

GOAL_RGBA = Rgba(0.9, 0.1, 0.1, 0.45)
BEAM_RGBA = Rgba(1.0, 0.0, 0.0, 1.0)
ESTIMATE_RGBA = Rgba(0.15, 0.35, 0.95, 0.6)
PARTICLE_RGBA = Rgba(1.0, 0.55, 0.0, 1.0)


def top_down_camera(meshcat: Meshcat, center_xy=(0.0, 0.06), half_height: float = 0.2) -> None:
    """An orthographic camera above the table looking down -z: +x right, +y up on screen.

    The browser's orbit controls keep the camera aimed at the world origin, so the camera sits
    straight above it (checked in headless Chromium: a camera offset in +y turns the view by
    180 degrees) and the view window is shifted by `center_xy` instead.
    """
    R_WC = RotationMatrix(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]))
    aspect = 4.0 / 3.0
    cx, cy = center_xy
    meshcat.Set2dRenderMode(X_WC=RigidTransform(R_WC, [0.0, 0.0, 1.0]),
                            xmin=cx - half_height * aspect, xmax=cx + half_height * aspect,
                            ymin=cy - half_height, ymax=cy + half_height)


def draw_goal(meshcat: Meshcat, scenario: Scenario, path: str = "/drake/goal") -> None:
    shape = scenario.object.shape
    meshcat.SetObject(path, object_geometry(shape), GOAL_RGBA)
    gx, gy = scenario.object.goal_xy
    meshcat.SetTransform(path, RigidTransform([gx, gy, object_half_height(shape)]))


class BeamVisualizer(LeafSystem):
    """Draws each ToF beam as a red segment from its module to its hit point (or 0 length).

    Inputs `beam_origins` (24) and `beam_hits` (24), W frame, m. Each beam is a unit segment
    along its own +z, posed and scaled per publish, so that recordings animate it.
    """

    def __init__(self, meshcat: Meshcat, num_beams: int = 8, period: float = 1 / 30,
                 prefix: str = "/drake/tof", line_width: float = 3.0):
        super().__init__()
        self._meshcat = meshcat
        self._n = num_beams
        self._prefix = prefix
        self.DeclareVectorInputPort("beam_origins", 3 * num_beams)
        self.DeclareVectorInputPort("beam_hits", 3 * num_beams)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)
        unit = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
        for k in range(num_beams):
            meshcat.SetLine(f"{prefix}/beam{k}", unit, line_width, BEAM_RGBA)

    def _draw(self, context):
        o = self.get_input_port(0).Eval(context).reshape(-1, 3)
        h = self.get_input_port(1).Eval(context).reshape(-1, 3)
        t = context.get_time()
        for k in range(self._n):
            v = h[k] - o[k]
            length = float(np.linalg.norm(v))
            path = f"{self._prefix}/beam{k}"
            R = (RotationMatrix.MakeFromOneVector(v / length, 2) if length > 1e-9
                 else RotationMatrix())
            self._meshcat.SetTransform(path, RigidTransform(R, o[k]), t)
            self._meshcat.SetProperty(path, "scale", [1.0, 1.0, max(length, 1e-6)], t)
            self._meshcat.SetProperty(path, "visible", length > 1e-9, t)


def add_station_visualization(builder, plant, scene_graph, tof, meshcat: Meshcat,
                              scenario: Scenario) -> None:
    """Hand, object (green), goal (red), beams (red) and contacts, viewed from above."""
    MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="visual"))
    ContactVisualizer.AddToBuilder(
        builder, plant, meshcat,
        ContactVisualizerParams(newtons_per_meter=100.0, radius=0.002,
                                prefix="contact_forces"))
    beams = builder.AddNamedSystem("beam_visualizer", BeamVisualizer(meshcat))
    builder.Connect(tof.GetOutputPort("beam_origins"), beams.get_input_port(0))
    builder.Connect(tof.GetOutputPort("beam_hits"), beams.get_input_port(1))
    draw_goal(meshcat, scenario)
    top_down_camera(meshcat)


class MeasuredHandVisualizer(LeafSystem):
    """Draws the hand at the measured joint / motor angles and the measured ToF beams in Meshcat.

    Inputs ``joint_position_measured`` (6), ``motor_position_measured`` (2),
    ``tof_range_measured`` (8, mm; 255 = no target -> no beam). Owns a separate hand-only
    plant + MeshcatVisualizer + BeamVisualizer Diagram that it poses and force-publishes at
    ``period`` (no physics is simulated), with the Diagram's time, so recordings animate it.
    """

    def __init__(self, scenario, meshcat, period: float = 1 / 30, prefix: str = "measured"):
        super().__init__()
        b = DiagramBuilder()
        plant, sg, handles = add_hand_plant(b, scenario, with_object=False)
        MeshcatVisualizer.AddToBuilder(b, sg, meshcat, MeshcatVisualizerParams(
            role=Role.kIllustration, prefix=f"{prefix}/visual"))
        beams = b.AddNamedSystem("beam_visualizer",
                                 BeamVisualizer(meshcat, prefix=f"/drake/{prefix}/tof"))
        self._display = b.Build()
        self._ctx = self._display.CreateDefaultContext()
        self._plant, self._handles = plant, handles
        self._plant_ctx = plant.GetMyMutableContextFromRoot(self._ctx)
        self._beams = beams
        self._beam_ctx = beams.GetMyMutableContextFromRoot(self._ctx)
        self._geometry = BeamGeometry.from_plant(plant, sg, handles)
        self.DeclareVectorInputPort("joint_position_measured", 6)
        self.DeclareVectorInputPort("motor_position_measured", 2)
        self.DeclareVectorInputPort("tof_range_measured", 8)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)

    def _draw(self, context):
        q = self.get_input_port(0).Eval(context)
        m = self.get_input_port(1).Eval(context)
        r = np.asarray(self.get_input_port(2).Eval(context), float)
        for joint, v in zip(self._handles.joints, q):
            joint.set_angle(self._plant_ctx, float(v))
        for joint, v in zip(self._handles.motors, m):
            joint.set_angle(self._plant_ctx, float(v))
        o, d = self._geometry.rays_from_plant(self._plant, self._plant_ctx)
        length = np.where((r < 255) & np.isfinite(r), r, 0.0) / 1000.0
        hits = o + d * length[:, None]
        self._beams.get_input_port(0).FixValue(self._beam_ctx, o.reshape(-1))
        self._beams.get_input_port(1).FixValue(self._beam_ctx, hits.reshape(-1))
        self._ctx.SetTime(context.get_time())
        self._display.ForcedPublish(self._ctx)
        return EventStatus.Succeeded()


def add_measured_hand_visualization(builder, source, scenario, meshcat):
    """Draws the hand at the measured joints with its measured beams, the goal and the
    top-down camera; `source` has outputs joint_position_measured, motor_position_measured
    and tof_range_measured (the status decoder, or a log playback)."""
    vis = builder.AddNamedSystem("measured_hand_visualizer",
                                 MeasuredHandVisualizer(scenario, meshcat))
    for name in ("joint_position_measured", "motor_position_measured", "tof_range_measured"):
        builder.Connect(source.GetOutputPort(name), vis.GetInputPort(name))
    draw_goal(meshcat, scenario)
    top_down_camera(meshcat)
    return vis
