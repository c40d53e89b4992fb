"""Meshcat layer of the estimator: the estimated object (translucent blue) and its particles
(orange).

Everything that moves is set with `time_in_recording`, so `Meshcat.StaticHtml()` replays
animate it. Point clouds are not animated in recordings, so a fixed subset of the particles
(`num_markers`, default 100) is drawn as small spheres whose transforms are set per publish; the
live view additionally gets a point cloud of all particles.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.perception import PointCloud
from pydrake.systems.framework import LeafSystem

from drake_hand.hand.models import object_geometry, object_half_height
from drake_hand.scenario import Scenario
from drake_hand.station.visualization import ESTIMATE_RGBA, PARTICLE_RGBA

__all__ = ["EstimatorVisualizer", "add_estimator_visualization"]


class EstimatorVisualizer(LeafSystem):
    """Inputs `object_pose_estimated` (3) and `particles` (abstract (N, D) array)."""

    def __init__(self, meshcat, scenario: Scenario, period: float = 1.0 / 15.0,
                 num_markers: int = 100, prefix: str = "/drake/estimator",
                 marker_radius: float = 0.0015, point_cloud: bool = True):
        super().__init__()
        self._meshcat = meshcat
        self._prefix = prefix
        self._z = object_half_height(scenario.object.shape)
        # Above the object's top face (and the hand plane, z = 70 mm): the top-down camera
        # would otherwise see the markers hidden inside the object and the estimate.
        self._plane_z = max(0.0725, 2.0 * self._z + 0.003)
        self._n = int(num_markers)
        self._cloud = point_cloud
        self.DeclareVectorInputPort("object_pose_estimated", 3)
        self.DeclareAbstractInputPort("particles", AbstractValue.Make(np.zeros((1, 2))))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)
        meshcat.SetObject(f"{prefix}/object", object_geometry(scenario.object.shape),
                          ESTIMATE_RGBA)
        for k in range(self._n):
            meshcat.SetObject(f"{prefix}/particles/p{k}", Sphere(marker_radius), PARTICLE_RGBA)

    def _draw(self, context):
        t = context.get_time()
        m = self._meshcat
        pose = self.get_input_port(0).Eval(context)
        m.SetTransform(f"{self._prefix}/object",
                       RigidTransform(RollPitchYaw(0, 0, pose[2]), [pose[0], pose[1], self._z]),
                       t)
        P = np.asarray(self.get_input_port(1).Eval(context))
        if P.ndim != 2 or P.shape[0] == 0:
            return
        idx = np.linspace(0, P.shape[0] - 1, min(self._n, P.shape[0])).astype(int)
        for k, i in enumerate(idx):
            m.SetTransform(f"{self._prefix}/particles/p{k}",
                           RigidTransform([P[i, 0], P[i, 1], self._plane_z]), t)
        if self._cloud:
            cloud = PointCloud(P.shape[0])
            xyz = np.vstack([P[:, 0], P[:, 1], np.full(P.shape[0], self._plane_z)])
            cloud.mutable_xyzs()[:] = xyz
            m.SetObject(f"{self._prefix}/cloud", cloud, point_size=0.002, rgba=PARTICLE_RGBA)


def add_estimator_visualization(builder, estimator, meshcat, scenario: Scenario, **kwargs):
    """Adds an `EstimatorVisualizer` ("estimator_visualizer") fed by `estimator`'s outputs."""
    vis = builder.AddNamedSystem("estimator_visualizer",
                                 EstimatorVisualizer(meshcat, scenario, **kwargs))
    builder.Connect(estimator.GetOutputPort("object_pose_estimated"), vis.get_input_port(0))
    builder.Connect(estimator.GetOutputPort("particles"), vis.get_input_port(1))
    return vis
