"""Where the eight ToF beams start, where they point, and what they can hit.

`BeamGeometry` is built once from a plant + scene graph: it lists every perception-role geometry
(the shapes a real beam would hit: the object, the other finger's links and cover, the palm),
their body and fixed pose on it, and the sensor frames. Poses are then read either from
SceneGraph (`QueryObject`, the simulated sensor) or from the plant's forward kinematics at given
joint angles (the particle filter's expected readings). Casting uses the one ray caster in
`drake_hand.geometry.raycast`. Lengths in metres here; the sensor models convert to mm.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import BodyIndex

from drake_hand.geometry.raycast import (
    BeamTarget,
    cast,
    cone_directions,
    shape_to_target,
)
from drake_hand.hand.models import object_geometry
from drake_hand.hand.plant import HandHandles


@dc.dataclass
class BeamGeometry:
    targets: list  # BeamTarget, group = index of the body the geometry is on
    geometry_ids: list  # GeometryId per target
    target_bodies: list  # BodyIndex per target
    X_BG: list  # RigidTransform of each geometry in its body frame
    sensor_bodies: list  # BodyIndex of each sensor frame's body (8)
    sensor_groups: np.ndarray  # (8,) group a beam ignores (its own fingertip body)
    X_BS: list  # RigidTransform of each sensor frame in its body (8)
    sensor_body_frame_ids: list  # FrameId of each sensor's body in SceneGraph
    is_object_target: np.ndarray  # (K,) bool: target belongs to the manipulated object

    @staticmethod
    def from_plant(plant, scene_graph, handles: HandHandles) -> "BeamGeometry":
        inspector = scene_graph.model_inspector()
        targets, gids, bodies, X_BG, is_obj = [], [], [], [], []
        for gid in inspector.GetAllGeometryIds(Role.kPerception):
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(gid))
            if body is None:
                continue
            try:
                target = shape_to_target(inspector.GetShape(gid), group=int(body.index()))
            except TypeError:
                continue  # meshes etc.: not part of this scene
            targets.append(target)
            gids.append(gid)
            bodies.append(body.index())
            X_BG.append(inspector.GetPoseInFrame(gid))
            is_obj.append(handles.object is not None
                          and body.model_instance() == handles.object)
        sensor_bodies = [f.body().index() for f in handles.tof_frames]
        return BeamGeometry(
            targets=targets, geometry_ids=gids, target_bodies=bodies, X_BG=X_BG,
            sensor_bodies=sensor_bodies,
            sensor_groups=np.array([int(b) for b in sensor_bodies]),
            X_BS=[f.GetFixedPoseInBodyFrame() for f in handles.tof_frames],
            sensor_body_frame_ids=[plant.GetBodyFrameIdOrThrow(b) for b in sensor_bodies],
            is_object_target=np.array(is_obj, dtype=bool),
        )

    def with_mount_errors(self, mount_error_deg) -> "BeamGeometry":
        """This geometry with each sensor frame turned by its mounting error: `mount_error_deg`
        (16 values, deg) is, per sensor in beam order, a rotation about the sensor frame's x
        axis and then one about its (new) y axis; the beam (the frame's z axis) tilts by about
        the two angles' root sum of squares. Empty: this geometry unchanged."""
        a = np.deg2rad(np.asarray(mount_error_deg, float)).reshape(-1, 2)
        if a.size == 0:
            return self
        X_BS = [X @ RigidTransform(RotationMatrix.MakeXRotation(rx)
                                   @ RotationMatrix.MakeYRotation(ry))
                for X, (rx, ry) in zip(self.X_BS, a, strict=True)]
        return dc.replace(self, X_BS=X_BS)

    # ------------------------------------------------------------------ poses
    def rays_from_query(self, query_object):
        """Beam origins (8,3) and unit directions (8,3) in W, from SceneGraph."""
        X = [query_object.GetPoseInWorld(fid) @ X_BS
             for fid, X_BS in zip(self.sensor_body_frame_ids, self.X_BS)]
        return _rays(X)

    def target_poses_from_query(self, query_object):
        """(R (K,3,3), p (K,3)) of the targets in W, from SceneGraph."""
        return _stack([query_object.GetPoseInWorld(g) for g in self.geometry_ids])

    def rays_from_plant(self, plant, plant_context):
        """Beam origins (8,3) and unit directions (8,3) in W, from the plant's kinematics."""
        X = [plant.EvalBodyPoseInWorld(plant_context, plant.get_body(b)) @ X_BS
             for b, X_BS in zip(self.sensor_bodies, self.X_BS)]
        return _rays(X)

    def target_poses_from_plant(self, plant, plant_context):
        """(R (K,3,3), p (K,3)) of the targets in W, from the plant's kinematics."""
        return _stack([plant.EvalBodyPoseInWorld(plant_context, plant.get_body(b)) @ X_BG
                       for b, X_BG in zip(self.target_bodies, self.X_BG)])

    def body_poses_from_plant(self, plant, plant_context) -> dict:
        """{body index (int): X_WB} for the sensor and target bodies, each read once from the
        plant's kinematics."""
        keys = dict.fromkeys(int(b) for b in [*self.sensor_bodies, *self.target_bodies])
        return {k: plant.EvalBodyPoseInWorld(plant_context, plant.get_body(BodyIndex(k)))
                for k in keys}

    def poses_from_plant(self, plant, plant_context, X_WB: dict | None = None, targets=None):
        """(origins (8,3), directions (8,3), R (K,3,3), p (K,3)) in W from the plant's
        kinematics (or from `body_poses_from_plant`'s X_WB): each body's pose read once, the
        compositions Drake's (X_WB @ X_BS, X_WB @ X_BG). `targets` (indices) limits R and p
        to those targets."""
        if X_WB is None:
            X_WB = self.body_poses_from_plant(plant, plant_context)
        m = len(self.sensor_bodies)
        ks = range(len(self.target_bodies)) if targets is None else targets
        M = np.array([(X_WB[int(b)] @ X).GetAsMatrix34()
                      for b, X in zip([*self.sensor_bodies, *(self.target_bodies[k] for k in ks)],
                                      [*self.X_BS, *(self.X_BG[k] for k in ks)])]
                     ).reshape(-1, 3, 4)
        o = np.ascontiguousarray(M[:m, :, 3])
        d = np.ascontiguousarray(M[:m, :, 2])
        return o, d, np.ascontiguousarray(M[m:, :, :3]), np.ascontiguousarray(M[m:, :, 3])


def _rays(X_WS):
    o = np.array([X.translation() for X in X_WS])
    d = np.array([X.rotation().matrix()[:, 2] for X in X_WS])
    return o, d


def _stack(X):
    if len(X) == 0:
        return np.zeros((0, 3, 3)), np.zeros((0, 3))
    return (np.array([x.rotation().matrix() for x in X]), np.array([x.translation() for x in X]))


def cast_beams(o, d, targets, R, p, exclude_group, cone_half_angle: float = 0.0,
               cone_rays: int = 1):
    """Nearest-hit distance (m) per beam, and the hit direction used.

    o, d: (..., M, 3) beams; targets with poses R (K,3,3), p (K,3) (each broadcast against the
    beams); exclude_group (M,) the group each beam ignores. With a cone, every beam is
    `cone_rays` rays within `cone_half_angle` (rad) and the nearest hit wins.
    Returns (t (..., M), d_hit (..., M, 3)).
    """
    if cone_half_angle > 0 and cone_rays > 1:
        dirs = cone_directions(d, cone_half_angle, cone_rays)  # (..., M, n, 3)
        t = cast(o[..., None, :], dirs, targets, list(R), list(p),
                 exclude_group=np.asarray(exclude_group)[..., None])
        k = np.argmin(t, axis=-1)
        t_min = np.take_along_axis(t, k[..., None], axis=-1)[..., 0]
        d_hit = np.take_along_axis(dirs, k[..., None, None], axis=-2)[..., 0, :]
        return t_min, d_hit
    t = cast(o, d, targets, list(R), list(p), exclude_group=exclude_group)
    return t, np.broadcast_to(d, t.shape + (3,))


def object_target(shape) -> BeamTarget:
    """The BeamTarget of a scenario object shape (for casting at hypothesised poses)."""
    return shape_to_target(object_geometry(shape), group=-1)
