"""Fingertip kinematics and the preset grasp (the paper's "preset pose" of first contact).

With one tendon per finger, a joint configuration is reached by sequencing the brakes: free one
joint per finger at a time (proximal first), and wind the spool until that joint reaches its
target; the tendon then holds it (`motor_angles_for`).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from scipy.optimize import least_squares

from drake_hand.scenario import Scenario
from drake_hand.station.plant import JOINT_NAMES, make_hand_plant

PAD_RADIUS = 0.030  # m, the contact surface about the module-arc centre (models/hand.sdf)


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


def preset_grasp(scenario: Scenario, xy=None, squeeze: float = 0.002,
                 kin: FingertipKinematics | None = None) -> np.ndarray:
    """Joint angles (6, rad) at which both pads touch the object at `xy` (default: initial).

    Each pad's arc centre is placed at R + 30 mm - `squeeze` from the object's axis, with the
    object in front of the module arc, and the two contacts antipodal (on a line through the
    object's axis) so that the squeeze does not push the object across the table; the remaining
    freedom keeps each finger's joints near equal flexion. Both fingers are solved together.
    For non-round objects R is the shape's inscribed radius in the plane.
    """
    kin = kin or FingertipKinematics.make(scenario)
    xy = np.asarray(scenario.object.initial_xy if xy is None else xy, float)
    radius = planar_radius(scenario.object.shape)

    def residual(q6):
        c = kin.pad_centers(q6)
        n = kin.pad_normals(q6)
        v = xy[None, :] - c  # pad centre -> object axis
        dist = np.linalg.norm(v, axis=1)
        u = v / dist[:, None]
        return np.concatenate([
            (dist - (radius + PAD_RADIUS - squeeze)) * 400.0,
            (n[:, 0] * u[:, 1] - n[:, 1] * u[:, 0]) * 1.5,  # object ahead of the module arc
            (u[0] + u[1]) * 1.0,  # antipodal contacts
            0.05 * (q6.reshape(2, 3) - q6.reshape(2, 3).mean(axis=1, keepdims=True)).ravel(),
        ])

    best = None
    for q0 in (np.full(3, 0.4), np.array([0.2, 0.5, 0.9]), np.array([0.6, 0.4, 0.2]),
               np.array([0.9, 0.2, 0.2])):
        for q1 in (np.full(3, 0.4), np.array([0.2, 0.5, 0.9]), np.array([0.9, 0.2, 0.2])):
            r = least_squares(residual, np.concatenate([q0, q1]), bounds=(0.0, np.pi / 2))
            if best is None or r.cost < best.cost:
                best = r
    return best.x


def planar_radius(shape) -> float:
    """The object's radius in the table plane (inscribed half-width for a box)."""
    from drake_hand.scenario import Box

    if isinstance(shape, Box):
        return min(shape.size[0], shape.size[1]) / 2
    return shape.radius


def motor_angles_for(scenario: Scenario, q6) -> np.ndarray:
    """Motor angles (rad) at which each finger's tendon is just taut at joint angles q6."""
    r = np.asarray(scenario.tendon.moment_arms)
    rs = scenario.tendon.spool_radius
    q6 = np.asarray(q6).reshape(2, 3)
    return (q6 @ r) / rs + scenario.tendon.slack


def brake_sequence_to(scenario: Scenario, q_target, q_start=None, order=(2, 1, 0)):
    """Steps [(motor (2,), brakes (6,))] that move the joints to q_target, one joint per finger
    at a time (each step frees joint i of both fingers). The default order, distal first,
    curls the fingertips before the proximal joints swing them onto the object, so the pads
    arrive along their normals instead of sweeping across the object."""
    q_target = np.asarray(q_target, float)
    q = np.zeros(6) if q_start is None else np.asarray(q_start, float).copy()
    steps = []
    for i in order:
        q[[i, 3 + i]] = q_target[[i, 3 + i]]
        brakes = np.ones(6)
        brakes[[i, 3 + i]] = 0
        steps.append((motor_angles_for(scenario, q), brakes))
    return steps


def pad_gaps(scenario: Scenario, q6, xy, kin: FingertipKinematics | None = None) -> np.ndarray:
    """(2,) distance (m) from each pad's contact surface to the object's side, for an upright
    round object with its axis at `xy`: <= 0 means touching (penetrating)."""
    kin = kin or FingertipKinematics.make(scenario)
    c = kin.pad_centers(np.asarray(q6, float))
    d = np.linalg.norm(c - np.asarray(xy, float)[None, :2], axis=1)
    return d - (planar_radius(scenario.object.shape) + PAD_RADIUS)


__all__ = ["FingertipKinematics", "pad_gaps", "preset_grasp", "motor_angles_for", "brake_sequence_to",
           "planar_radius", "JOINT_NAMES"]
