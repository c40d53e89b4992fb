"""Planar kinematics of the hand: fingertip pad centres and normals, and pad-to-object gaps.

Frames and units as docs/architecture.md: world frame W, table plane x-y, m and rad. Every finger
joint turns about +z or -z (models/hand.sdf), so the pads move in the hand plane.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np

from drake_hand.hand.hand_sdf import R_PAD
from drake_hand.hand.plant import JOINT_NAMES, make_hand_plant
from drake_hand.scenario import Box, Scenario

PAD_RADIUS = R_PAD  # m, the contact surface about the module-arc centre (models/hand.sdf)


@dc.dataclass
class FingertipKinematics:
    """Planar forward kinematics of both fingertips from a hand-only plant.

    `pad_centers(q6)` -> (2, 2): the module-arc centres (x, y) in W;
    `pad_normals(q6)` -> (2, 2): unit directions of the module arc's centre line in W.
    """

    plant: object
    context: object
    tips: tuple
    pad_center_in_tip: np.ndarray  # (2, 3)
    pad_normal_in_tip: np.ndarray  # (2, 3)
    q_index: np.ndarray

    @staticmethod
    def make(scenario: Scenario) -> "FingertipKinematics":
        plant, _, handles, _ = make_hand_plant(scenario, with_object=False, with_table=False)
        context = plant.CreateDefaultContext()
        tips = tuple(plant.GetBodyByName(f"{s}_tip") for s in ("left", "right"))
        centers, normals = [], []
        for s in range(2):
            frames = handles.tof_frames[4 * s: 4 * s + 4]
            o = np.array([f.GetFixedPoseInBodyFrame().translation() for f in frames])
            d = np.array([f.GetFixedPoseInBodyFrame().rotation().matrix()[:, 2] for f in frames])
            centers.append(_arc_center(o, d))
            n = d.mean(axis=0)
            normals.append(n / np.linalg.norm(n))
        return FingertipKinematics(plant, context, tips, np.array(centers), np.array(normals),
                                   handles.joint_q_index)

    def _set(self, q6):
        q = self.plant.GetPositions(self.context)
        q[self.q_index] = q6
        self.plant.SetPositions(self.context, q)

    def pad_centers(self, q6) -> np.ndarray:
        self._set(q6)
        return np.array([
            (self.plant.EvalBodyPoseInWorld(self.context, b) @ c)[:2]
            for b, c in zip(self.tips, self.pad_center_in_tip)])

    def pad_normals(self, q6) -> np.ndarray:
        self._set(q6)
        return np.array([
            (self.plant.EvalBodyPoseInWorld(self.context, b).rotation() @ n)[:2]
            for b, n in zip(self.tips, self.pad_normal_in_tip)])


def _arc_center(o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The common centre of modules at o (4,3) pointing along d (4,3) (least squares)."""
    # o_k = c + r d_k  =>  solve for c (3) and r (1).
    A = np.zeros((12, 4))
    for k in range(4):
        A[3 * k: 3 * k + 3, :3] = np.eye(3)
        A[3 * k: 3 * k + 3, 3] = d[k]
    sol, *_ = np.linalg.lstsq(A, o.reshape(-1), rcond=None)
    return sol[:3]


def planar_radius(shape) -> float:
    """The object's radius in the table plane (inscribed half-width for a box)."""
    if isinstance(shape, Box):
        return min(shape.size[0], shape.size[1]) / 2
    return shape.radius


def footprint_radius(shape) -> float:
    """The radius [m] of the circle about the object's axis that contains its footprint in the
    table plane (a box's half-diagonal; a cylinder's radius)."""
    if isinstance(shape, Box):
        return 0.5 * float(np.hypot(shape.size[0], shape.size[1]))
    return float(shape.radius)


class PlanarHandKinematics:
    """Vectorized planar forward kinematics of the two pad centres (W frame x, y in m).

    Read once from the plant at q = 0 (joint positions, axis signs, pad-centre offsets); every
    finger joint turns about +z or -z, which is what models/hand.sdf has.
    """

    def __init__(self, scenario: Scenario):
        kin = FingertipKinematics.make(scenario)
        plant, ctx = kin.plant, kin.context
        plant.SetPositions(ctx, np.zeros(plant.num_positions()))
        joints = [plant.GetJointByName(n) for n in JOINT_NAMES]
        self.J = np.array([j.frame_on_child().CalcPoseInWorld(ctx).translation()[:2]
                           for j in joints]).reshape(2, 3, 2)
        self.sign = np.array([np.sign(j.revolute_axis()[2]) for j in joints]).reshape(2, 3)
        self.C0 = kin.pad_centers(np.zeros(6))  # (2, 2)

    @staticmethod
    def _rot(theta, v):
        c, s = np.cos(theta), np.sin(theta)
        return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], -1)

    def pad_centers(self, q6) -> np.ndarray:
        """q6 (..., 6) -> pad centres (..., 2, 2) [finger, xy]."""
        q = np.asarray(q6, float).reshape(q6.shape[:-1] + (2, 3))
        theta = np.cumsum(q * self.sign, axis=-1)  # (..., 2, 3)
        J, C0 = self.J, self.C0
        p1 = J[:, 0] + self._rot(theta[..., 0], J[:, 1] - J[:, 0])
        p2 = p1 + self._rot(theta[..., 1], J[:, 2] - J[:, 1])
        return p2 + self._rot(theta[..., 2], C0 - J[:, 2])


def pad_gaps(centers, obj_xy, obj_theta, shape) -> np.ndarray:
    """Distance (m) from each pad's surface to the object's outline in the table plane.

    centers (..., 2, 2), obj_xy (..., 2), obj_theta (...,) -> (..., 2); <= 0 is touching.
    Round shapes are circles of their radius; a box is its footprint rectangle.
    """
    d = centers - obj_xy[..., None, :]
    if isinstance(shape, Box):
        c, s = np.cos(obj_theta)[..., None], np.sin(obj_theta)[..., None]
        local = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], -1)
        half = np.array(shape.size[:2]) / 2
        out = np.maximum(np.abs(local) - half, 0.0)
        inside = np.min(half - np.abs(local), axis=-1)
        dist = np.where(np.all(np.abs(local) <= half, axis=-1), -inside,
                        np.linalg.norm(out, axis=-1))
    else:
        dist = np.linalg.norm(d, axis=-1) - shape.radius
    return dist - PAD_RADIUS


def yaw_from_quaternion(w, x, y, z):
    """The rotation about W's z axis (rad) of the unit quaternion (w, x, y, z); arrays allowed."""
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
