"""Meshcat layer of the estimator: the estimated object (translucent blue), its particles
(orange) and its spread: the 2-sigma ellipse of the estimate's planar covariance (a thin disc
above the object, scaled and turned to the covariance's principal axes).

Everything that moves is set with `time_in_recording`, so `Meshcat.StaticHtml()` replays
animate it. Point clouds are not animated in recordings, so a fixed subset of the particles
(`num_markers`, default 100) is drawn as small spheres whose transforms are set per publish; the
live view additionally gets a point cloud of all particles.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.perception import PointCloud
from pydrake.systems.framework import LeafSystem

from drake_hand.hand.models import object_geometry, object_half_height
from drake_hand.scenario import Scenario
from drake_hand.station.visualization import ESTIMATE_RGBA, PARTICLE_RGBA

__all__ = ["EstimatorVisualizer", "add_estimator_visualization", "spread_ellipse"]


class EstimatorVisualizer(LeafSystem):
    """Inputs `object_pose_estimated` (3), `particles` (abstract (N, D) array) and, when
    connected, `object_pose_covariance` (9, row-major 3x3) for the spread ellipse."""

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
        self._cov_port = self.DeclareVectorInputPort("object_pose_covariance", 9)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)
        meshcat.SetObject(f"{prefix}/object", object_geometry(scenario.object.shape),
                          ESTIMATE_RGBA)
        for k in range(self._n):
            meshcat.SetObject(f"{prefix}/particles/p{k}", Sphere(marker_radius), PARTICLE_RGBA)
        # Unit-radius disc, scaled per publish to the 2-sigma ellipse.
        meshcat.SetObject(f"{prefix}/spread/ellipse", Cylinder(1.0, 0.0005),
                          Rgba(0.1, 0.3, 1.0, 0.35))

    def _draw(self, context):
        t = context.get_time()
        m = self._meshcat
        pose = self.get_input_port(0).Eval(context)
        m.SetTransform(f"{self._prefix}/object",
                       RigidTransform(RollPitchYaw(0, 0, pose[2]), [pose[0], pose[1], self._z]),
                       t)
        if self._cov_port.HasValue(context):
            axes, yaw = spread_ellipse(np.asarray(self._cov_port.Eval(context)).reshape(3, 3))
            m.SetTransform(f"{self._prefix}/spread",
                           RigidTransform(RollPitchYaw(0, 0, yaw),
                                          [pose[0], pose[1], self._plane_z + 0.001]), t)
            m.SetProperty(f"{self._prefix}/spread/ellipse", "scale",
                          [max(axes[0], 1e-4), max(axes[1], 1e-4), 1.0], t)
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


def spread_ellipse(cov, n_sigma: float = 2.0):
    """(semi-axes (2,) [m], yaw [rad] of the first axis) of the n-sigma ellipse of the planar
    (x, y) block of a 3x3 covariance [m^2]."""
    vals, vecs = np.linalg.eigh(np.asarray(cov, float)[:2, :2])
    vals = np.maximum(vals[::-1], 0.0)  # major first
    major = vecs[:, 1]
    return n_sigma * np.sqrt(vals), float(np.arctan2(major[1], major[0]))


def add_estimator_visualization(builder, estimator, meshcat, scenario: Scenario, **kwargs):
    """Adds an `EstimatorVisualizer` ("estimator_visualizer") fed by `estimator`'s outputs."""
    vis = builder.AddNamedSystem("estimator_visualizer",
                                 EstimatorVisualizer(meshcat, scenario, **kwargs))
    builder.Connect(estimator.GetOutputPort("object_pose_estimated"), vis.get_input_port(0))
    builder.Connect(estimator.GetOutputPort("particles"), vis.get_input_port(1))
    builder.Connect(estimator.GetOutputPort("object_pose_covariance"),
                    vis.GetInputPort("object_pose_covariance"))
    return vis
