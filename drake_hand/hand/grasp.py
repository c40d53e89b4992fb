"""Grasp planning: the preset grasp (the paper's "preset pose" of first contact), the tendon
model and brake sequencing.

With one tendon per finger, a joint configuration is reached by sequencing the brakes: free one
joint per finger at a time, and wind the spool until that joint reaches its target; the tendon
then holds it (`motor_angles_for`, `brake_sequence_to`, `stage_durations`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from drake_hand.hand.kinematics import PAD_RADIUS, FingertipKinematics, pad_gaps, planar_radius
from drake_hand.scenario import Box, Scenario


FACE_MARGIN = 0.005  # m, a box contact's least distance from the face's edges


def preset_grasp(scenario: Scenario, xy=None, squeeze: float = 0.002,
                 kin: FingertipKinematics | None = None) -> np.ndarray:
    """Joint angles (6, rad) at which both pads touch the object at `xy` (default: initial).

    Each pad's arc centre is placed at R + 30 mm - `squeeze` from the object's axis, with the
    object in front of the module arc, and the two contacts antipodal (on a line through the
    object's axis) so that the squeeze does not push the object across the table; the remaining
    freedom keeps each finger's joints near equal flexion. Both fingers are solved together.
    A box (at the scenario's initial yaw) is grasped on two opposite faces, both contacts at the
    same height along the faces and at least FACE_MARGIN from their edges: contacts not on one
    normal of the faces would form a couple that turns the box while the fingers close (a
    grasp planned for the box's inscribed circle puts the pads up to 16 mm inside a 70 mm box),
    and each pad on its own side of the box (a face beyond the far finger's reach otherwise
    ends with both pads on the near face, docs/analysis/box_stall/README.md).
    """
    kin = kin or FingertipKinematics.make(scenario)
    xy = np.asarray(scenario.object.initial_xy if xy is None else xy, float)
    shape = scenario.object.shape
    radius = planar_radius(shape)
    yaw = float(scenario.object.initial_theta)
    box = isinstance(shape, Box)
    half_x, half_y = (shape.size[0] / 2, shape.size[1] / 2) if box else (0.0, 0.0)

    def residual(q6):
        c = kin.pad_centers(q6)
        n = kin.pad_normals(q6)
        v = xy[None, :] - c  # pad centre -> object axis
        dist = np.linalg.norm(v, axis=1)
        u = v / dist[:, None]
        if box:  # the pads on opposite faces at the same height along them: no couple
            contact = (pad_gaps(c, xy, yaw, shape) + squeeze) * 400.0
            ly = -np.sin(yaw) * v[:, 0] + np.cos(yaw) * v[:, 1]  # contact heights, box frame
            on_face = np.maximum(np.abs(ly) - (half_y - FACE_MARGIN), 0.0)
            # each pad beyond its own face (the left pad's centre left of the -x face, the
            # right's right of the +x face): a far face out of reach must not let both pads
            # settle on the near face, where their contact residuals are both met
            lx = np.cos(yaw) * v[:, 0] + np.sin(yaw) * v[:, 1]  # pad -> axis, box frame
            own_side = np.maximum([half_x - lx[0], half_x + lx[1]], 0.0)
            face = np.concatenate([[(ly[0] - ly[1]) * 100.0], on_face * 400.0,
                                   own_side * 400.0])
        else:
            contact = (dist - (radius + PAD_RADIUS - squeeze)) * 400.0
            face = []
        return np.concatenate([
            contact, face,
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


def stage_durations(scenario: Scenario, steps, settle: float = 0.4) -> list[float]:
    """How long each brake-sequence stage takes: its largest motor move at the servos'
    profile velocity, plus `settle` s."""
    v = scenario.servo.profile_velocity
    prev = np.zeros(2)
    out = []
    for m, _ in steps:
        move = float(np.max(np.abs(np.asarray(m) - prev)))
        out.append((move / v if v > 0 else 0.0) + settle)
        prev = np.asarray(m)
    return out
