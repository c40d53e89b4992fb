"""Grasp planning: the preset grasp (the paper's "preset pose" of first contact), the tendon
model and brake sequencing.

With one tendon per finger, a joint configuration is reached by sequencing the brakes: free one
joint per finger at a time, and wind the spool until that joint reaches its target; the tendon
then holds it (`motor_angles_for`, `brake_sequence_to`, `stage_durations`). The approach's
path to the grasp: `approach_sequence`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from drake_hand.hand.hand_sdf import JOINT_UPPER_LIMIT
from drake_hand.hand.kinematics import PAD_RADIUS, FingertipKinematics, pad_gaps, planar_radius
from drake_hand.hand.plant import make_hand_plant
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
            r = least_squares(residual, np.concatenate([q0, q1]),
                              bounds=(0.0, JOINT_UPPER_LIMIT))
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
    return brake_sequence_along(scenario, [(i, q_target[[i, 3 + i]]) for i in order], q_start)


def brake_sequence_along(scenario: Scenario, stages, q_start=None):
    """Steps [(motor (2,), brakes (6,))] through `stages` [(joint index i in a finger, the
    targets (2,) of joint i of the left and right finger, rad)], one stage per step with
    joint i of both fingers free."""
    q = np.zeros(6) if q_start is None else np.asarray(q_start, float).copy()
    steps = []
    for i, targets in stages:
        q[[i, 3 + i]] = targets
        brakes = np.ones(6)
        brakes[[i, 3 + i]] = 0
        steps.append((motor_angles_for(scenario, q), brakes))
    return steps


def approach_stages(q_grasp, over_curl: bool = False) -> list:
    """The approach's stages [(joint index in a finger, (2,) targets)] to the grasp q_grasp
    (6,): distal, middle, proximal (`brake_sequence_to`'s order); with over_curl the distal
    joints first curl to their limit, so that the middle joint swings a tighter fingertip,
    and open to their grasp angle before the proximal stage. A box far face that the far
    finger reaches as a hook short of its joint limits is then reached without the pad
    passing through the top far corner (docs/analysis/box_stall/README.md)."""
    q = np.asarray(q_grasp, float)
    pair = lambda i: q[[i, 3 + i]]  # noqa: E731
    if over_curl:
        return [(2, np.full(2, JOINT_UPPER_LIMIT)), (1, pair(1)), (2, pair(2)), (0, pair(0))]
    return [(2, pair(2)), (1, pair(1)), (0, pair(0))]


def finger_overlap(scenario: Scenario):
    """A function q6 (6,) rad -> the deepest overlap (m, >= 0) of a finger link with the object
    at its initial pose, from SceneGraph signed distances between the object and the finger
    links (one hand plant, built here, for all its calls)."""
    plant, scene_graph, h, diagram = make_hand_plant(scenario)
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    query_port = scene_graph.get_query_output_port()
    sgc = scene_graph.GetMyContextFromRoot(context)
    inspector = scene_graph.model_inspector()
    object_frame = plant.GetBodyFrameIdOrThrow(h.object_body.index())
    finger_frames = {plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(f"{side}_{link}", h.hand)
                                                 .index())
                     for side in ("left", "right") for link in ("link0", "link1", "tip")}

    def depth(q6) -> float:
        for joint, v in zip(h.joints, q6):
            joint.set_angle(pc, float(v))
        deepest = 0.0
        for pair in query_port.Eval(sgc).ComputeSignedDistancePairwiseClosestPoints(0.02):
            frames = {inspector.GetFrameId(pair.id_A), inspector.GetFrameId(pair.id_B)}
            if object_frame in frames and frames & finger_frames:
                deepest = max(deepest, -pair.distance)
        return deepest

    return depth


def approach_overlaps(scenario: Scenario, stage_lists, samples_per_stage: int = 40) -> list:
    """For each stage list of `stage_lists`, the deepest finger-object overlap (m, >= 0,
    `finger_overlap`) while the joints move through its stages from zero, sampled
    `samples_per_stage` times per stage."""
    depth = finger_overlap(scenario)
    out = []
    for stages in stage_lists:
        q = np.zeros(6)
        deepest = 0.0
        for i, targets in stages:
            start = q[[i, 3 + i]].copy()
            for t in np.linspace(0.0, 1.0, samples_per_stage + 1)[1:]:
                q[[i, 3 + i]] = start + t * (np.asarray(targets) - start)
                deepest = max(deepest, depth(q))
        out.append(deepest)
    return out


def approach_depth_and_squeeze(scenario: Scenario, q_grasp=None,
                               kin: FingertipKinematics | None = None) -> tuple[float, float]:
    """(m, m) the deepest finger-object overlap on the distal-first approach to `q_grasp`
    (default: the preset grasp) with the object at its initial pose (`approach_overlaps`), and
    the grasp's own squeeze there (its deepest pad gap, made positive). An overlap beyond the
    squeeze is the approach clipping the object on its way (docs/analysis/box_stall/)."""
    kin = kin or FingertipKinematics.make(scenario)
    q = preset_grasp(scenario, kin=kin) if q_grasp is None else np.asarray(q_grasp, float)
    o = scenario.object
    gaps = pad_gaps(kin.pad_centers(q), np.asarray(o.initial_xy), o.initial_theta, o.shape)
    return approach_overlaps(scenario, [approach_stages(q)])[0], -float(np.min(gaps))


# m: over-curl is taken where it passes this much less deep into the object than distal-first
OVER_CURL_GAIN = 0.0005


def approach_sequence(scenario: Scenario, q_grasp):
    """The controller's approach steps [(motor (2,), brakes (6,))] to q_grasp, by
    `controller.approach_path`: "distal_first" (`brake_sequence_to`), or "least_overlap":
    over-curl (`approach_stages`) where its kinematic sweep passes at least OVER_CURL_GAIN
    less deep into the object at its initial pose than distal-first's, else distal-first."""
    stages = approach_stages(q_grasp)
    if scenario.controller.approach_path == "least_overlap":
        curled = approach_stages(q_grasp, over_curl=True)
        plain_depth, curled_depth = approach_overlaps(scenario, [stages, curled])
        if curled_depth < plain_depth - OVER_CURL_GAIN:
            stages = curled
    return brake_sequence_along(scenario, stages)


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
