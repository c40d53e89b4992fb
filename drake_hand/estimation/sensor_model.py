"""The particle filter's sensor model: expected ToF readings and the penetration check.

`BeamSensorModel.hand_view(q6)` poses a private hand + table plant (no object) at the measured
joints and returns everything a weight update needs at those joints (`HandView`): the beams'
origins and directions in W, their nearest hit on the hand or table, the poses of the hand's
geometry and the pad centres. `expected_readings` casts the object's shape at every particle
pose (one vectorized call, particles x beams) with the one ray caster
(`drake_hand.geometry.raycast`, as the simulated sensor) and reports what the VL6180X would:
misses and hits beyond the no-target distance read z_max, hits closer than the minimum range
read the minimum range. `penetrating` flags particles whose footprint overlaps a pad or link.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numba
import numpy as np
from pydrake.multibody.tree import BodyIndex

from drake_hand.geometry.raycast import (NJIT, cast, nearest_box_cylinder_hits,
                                         upright_cylinder_hits)
from drake_hand.hand.kinematics import (PAD_RADIUS, FingertipKinematics, footprint_radius,
                                        planar_radius)
from drake_hand.hand.models import object_half_height
from drake_hand.hand.plant import SIDES, make_hand_plant
from drake_hand.scenario import Scenario
from drake_hand.sensing.beams import BeamGeometry, cast_beams, object_target
from drake_hand.sensing.tof_system import NUM_BEAMS

# A particle "penetrates" when its footprint overlaps a pad or link by more than this (m). The
# PDMS pads are compliant and the preset grasp squeezes by 2 mm, so a true pose overlaps the
# rigid pad model by a few mm.
PENETRATION_TOLERANCE = 0.004


@dc.dataclass(frozen=True)
class HandView:
    """The hand at one joint measurement, in W (m)."""

    origins: np.ndarray  # (8, 3) beam origins
    directions: np.ndarray  # (8, 3) unit beam directions
    hand_hit: np.ndarray  # (8,) distance to the nearest hand/table hit (inf: none)
    target_rotations: np.ndarray  # (K, 3, 3) poses of the hand/table geometry
    target_positions: np.ndarray  # (K, 3)
    pad_centers: np.ndarray  # (2, 2) module-arc centres (x, y)


class BeamSensorModel:
    """See the module docstring. `state_dim` is the filter's D (2: x, y; 3: x, y, theta); for a
    box with D = 2 the object's yaw is `fixed_yaw`. `cone_half_angle_deg` > 0 with
    `cone_rays` > 1 models the conic field of view (nearest hit of the cone's rays)."""

    def __init__(self, scenario: Scenario, state_dim: int, fixed_yaw: float,
                 cone_half_angle_deg: float, cone_rays: int):
        obj = scenario.object
        cfg = scenario.estimator
        self.D = state_dim
        self._fixed_yaw = float(fixed_yaw)
        self._z_max = cfg.z_max_mm
        self._z_obj = object_half_height(obj.shape)
        self._radius = planar_radius(obj.shape)
        self._reach = footprint_radius(obj.shape)
        tof = scenario.tof
        self._cone = float(np.deg2rad(cone_half_angle_deg))
        self._cone_rays = int(cone_rays)
        self._use_cone = self._cone > 0 and self._cone_rays > 1
        self._min_range = float(tof.min_range_mm)
        # The filter's per-sensor range offsets (m): `estimator.tof_offset_mm`, a calibration.
        self._offset_m = (np.asarray(cfg.tof_offset_mm, float) * 1e-3 if cfg.tof_offset_mm
                          else np.zeros(NUM_BEAMS))
        self._no_target_beyond = float(min(tof.no_target_beyond_mm, tof.max_range_mm))

        plant, sg, h, diagram = make_hand_plant(scenario, with_object=False, with_table=True)
        self._plant, self._hand_diagram, self._h = plant, diagram, h
        # A forward-kinematics workspace: hand_view() sets every position it reads, so no
        # value carries from one call to the next.
        self._fk_context = plant.CreateDefaultContext()
        self._beams = BeamGeometry.from_plant(plant, sg, h)
        self._obj_target = object_target(obj.shape)
        self._bound_radius = _bounding_radius(self._obj_target)
        # Penetration model: pads (module-arc centres on the tips) and the finger link boxes.
        kin = FingertipKinematics.make(scenario)
        self._tip_bodies = [plant.GetBodyByName(f"{s}_tip", h.hand) for s in ("left", "right")]
        self._pad_in_tip = kin.pad_center_in_tip
        self._tip_indices = [int(b.index()) for b in self._tip_bodies]
        link_idx, link_half = [], []
        for k, t in enumerate(self._beams.targets):
            body = plant.get_body(self._beams.target_bodies[k])
            if (t.kind == "box" and body.model_instance() == h.hand
                    and "spool" not in body.name()):
                link_idx.append(k)
                link_half.append(0.5 * np.array(t.dims[:2]))
        self._link_idx = np.array(link_idx, int)
        self._link_half = np.array(link_half).reshape(-1, 2)
        moved = {int(b) for b in plant.GetBodiesKinematicallyAffectedBy(
            [j.index() for j in h.joints])}
        # The links that the finger joints move (the palm's boxes are not fingers: `clearance`).
        self._finger_links = np.array(
            [int(self._beams.target_bodies[k]) in moved for k in self._link_idx], bool)
        self._finger_link_idx = self._link_idx[self._finger_links]
        # Which finger (0 left, 1 right: the pad order) each of those links belongs to.
        side = [plant.get_body(self._beams.target_bodies[k]).name().split("_")[0]
                for k in self._finger_link_idx]
        self._link_finger = np.array([SIDES.index(n) for n in side], int)
        # Hand-geometry casting: boxes and cylinders in one compiled loop, other kinds by `cast`
        # (the indices by kind are also what experiments/pf_reference.py casts with).
        kinds = np.array([t.kind for t in self._beams.targets])
        groups = np.array([t.group for t in self._beams.targets])
        self._box_idx = np.flatnonzero(kinds == "box")
        self._cyl_idx = np.flatnonzero(kinds == "cylinder")
        self._other_idx = np.flatnonzero((kinds != "box") & (kinds != "cylinder"))
        dims = [t.dims for t in self._beams.targets]
        self._bc_idx = np.flatnonzero((kinds == "box") | (kinds == "cylinder"))
        self._all_bc = len(self._bc_idx) == len(kinds)
        self._bc_is_box = kinds[self._bc_idx] == "box"
        self._bc_dims = np.array([(list(dims[k]) + [0.0])[:3] for k in self._bc_idx],
                                 float).reshape(-1, 3)
        cyl = np.array([dims[k] for k in self._cyl_idx]).reshape(-1, 2)
        self._cyl_r, self._cyl_l = cyl[:, 0:1], cyl[:, 1:2]
        # (K, 8) True where target k is the beam's own fingertip (ignored, as in the sensor).
        self._excluded = groups[:, None] == self._beams.sensor_groups[None, :]
        # The targets on bodies that the finger joints do not move (palm, table, spools: only
        # the finger joints are ever set in this context) are posed once.
        self._moving = [k for k, b in enumerate(self._beams.target_bodies) if int(b) in moved]
        _, _, self._static_R, self._static_pos = self._beams.poses_from_plant(
            plant, self._fk_context)
        # The bodies hand_view reads: the sensors', the moving targets' and the tips.
        keys = dict.fromkeys([*(int(b) for b in self._beams.sensor_bodies),
                              *(int(self._beams.target_bodies[k]) for k in self._moving),
                              *self._tip_indices])
        self._fk_bodies = [(k, plant.get_body(BodyIndex(k))) for k in keys]

    def hand_view(self, q6) -> HandView:
        """The hand at joints q6 (6, rad): beams, hand hits, geometry poses, pad centres."""
        p, ctx = self._plant, self._fk_context
        q = p.GetPositions(ctx)
        q[self._h.joint_q_index] = q6
        p.SetPositions(ctx, q)
        X_WB = {k: p.EvalBodyPoseInWorld(ctx, body) for k, body in self._fk_bodies}
        o, d, R_moving, pos_moving = self._beams.poses_from_plant(p, ctx, X_WB, self._moving)
        R, pos = self._static_R.copy(), self._static_pos.copy()
        R[self._moving], pos[self._moving] = R_moving, pos_moving
        pads = np.array([(X_WB[b] @ c_tip)[:2]
                         for b, c_tip in zip(self._tip_indices, self._pad_in_tip)])
        t_hand = self._hand_hits(o, d, R, pos, self._cone, self._use_cone)
        return HandView(o, d, t_hand, R, pos, pads)

    def hand_hits(self, view: HandView, cone_half_angle_deg: float) -> np.ndarray:
        """The nearest hand/table hit (8,) [m] of the beams of `view` as a model with this cone
        half-angle (deg) and this model's `cone_rays` would cast them (its `hand_view`'s
        `hand_hit`, the same numbers): a calibration's cone grid with one model."""
        cone = float(np.deg2rad(cone_half_angle_deg))
        return self._hand_hits(view.origins, view.directions, view.target_rotations,
                               view.target_positions, cone, cone > 0 and self._cone_rays > 1)

    def _hand_hits(self, o, d, R, pos, cone: float, use_cone: bool) -> np.ndarray:
        if use_cone:
            t_hand, _ = cast_beams(o, d, self._beams.targets, R, pos, self._beams.sensor_groups,
                                   cone, self._cone_rays)
            return t_hand
        return self._cast_hand(o, d, R, pos)

    def _cast_hand(self, o, d, R, pos) -> np.ndarray:
        """Nearest hand/table hit (8,) [m]: `cast`'s result (boxes and cylinders in one
        compiled loop, the same numbers)."""
        bc = self._bc_idx
        if self._all_bc:
            t = nearest_box_cylinder_hits(o, d, R, pos, self._bc_is_box, self._bc_dims,
                                          self._excluded)
        else:
            t = nearest_box_cylinder_hits(o, d, R[bc], pos[bc], self._bc_is_box, self._bc_dims,
                                          self._excluded[bc])
            for k in self._other_idx:
                tk = cast(o, d, [self._beams.targets[k]], [R[k]], [pos[k]])
                tk[self._excluded[k]] = np.inf
                np.minimum(t, tk, out=t)
        return t

    def expected_readings(self, particles, view: HandView, with_object_mask: bool = False):
        """z* (N, 8) [mm] for particles (N, D), as the VL6180X would report them (no noise).

        With `with_object_mask`, also returns (z_hand (8,), on_object (N, 8) bool): the reading
        of each beam when it does not end on the object (the same for every particle), and
        where it does end on the object within the no-target distance. Beams that no particle's
        bounding sphere can reach are not cast at all (exact: they would miss).
        """
        o, d, t_hand = view.origins, view.directions, view.hand_hit
        n, m = particles.shape[0], o.shape[0]
        if self._use_cone:  # the cone spreads the beam: no culling, every beam is cast
            cols = np.arange(m)
        else:
            cols = _reachable_beams(particles, o, d, self._z_obj, self._bound_radius)
        # Beam-major (8, N) storage, returned as (N, 8) views: sums over beams stay cheap.
        t_obj = np.empty((cols.shape[0], n))  # row k: beam cols[k]
        if cols.size:
            if self._obj_target.kind == "cylinder" and not self._use_cone:  # upright: fast path
                # Contiguous coordinates: the loop vectorizes (3x faster than strided).
                upright_cylinder_hits(o, d, cols, np.ascontiguousarray(particles[:, 0]),
                                      np.ascontiguousarray(particles[:, 1]), self._z_obj,
                                      *self._obj_target.dims, t_obj)
            else:
                t_obj[:] = self._cast_object(particles, o[cols], d[cols]).T
        z, on_object, z_hand = _object_readings(t_obj, cols, t_hand, self._offset_m,
                                                self._no_target_beyond, self._z_max,
                                                self._min_range)
        if with_object_mask:
            return z.T, (z_hand, on_object.T)
        return z.T

    def object_poses(self, particles):
        """The object's poses in W at particles (N, D): (R (N, 1, 3, 3), or (1, 1, 3, 3) for a
        shape symmetric about z; p (N, 1, 3)), shaped to broadcast against (N, beams)."""
        n = particles.shape[0]
        p = np.empty((n, 1, 3))
        p[:, 0, 0] = particles[:, 0]
        p[:, 0, 1] = particles[:, 1]
        p[:, 0, 2] = self._z_obj
        if self._obj_target.kind != "box":  # rotationally symmetric about z: yaw does not matter
            return np.eye(3)[None, None], p
        th = particles[:, 2] if self.D == 3 else np.full(n, self._fixed_yaw)
        c, s = np.cos(th), np.sin(th)
        R = np.zeros((n, 1, 3, 3))
        R[:, 0, 0, 0] = c
        R[:, 0, 0, 1] = -s
        R[:, 0, 1, 0] = s
        R[:, 0, 1, 1] = c
        R[:, 0, 2, 2] = 1.0
        return R, p

    def _cast_object(self, particles, o, d) -> np.ndarray:
        """Object hits (N, m) [m] (inf: miss) of beams (o, d) (m, 3) at every particle pose
        (the general caster; an upright cylinder without a cone takes `upright_cylinder_hits`
        in `expected_readings`)."""
        R, p = self.object_poses(particles)
        if self._use_cone:  # the sensor's conic field of view: nearest hit of the cone's rays
            t, _ = cast_beams(o[None], d[None], [self._obj_target], [R[..., None, :, :]],
                              [p[..., None, :]], np.full(o.shape[0], -999), self._cone,
                              self._cone_rays)
            return t
        return cast(o[None], d[None], [self._obj_target], [R], [p])

    def clearance(self, particles, view: HandView) -> np.ndarray:
        """(N,) [m]: the planar gap between each particle's footprint and the nearest fingertip
        pad (circle of PAD_RADIUS about the module-arc centre) or finger link (box) at `view`'s
        joints; negative where they overlap. A box's footprint is taken as its circumscribed
        circle, so a box counts as nearer than it is (never as untouched when it is touched)."""
        k = self._finger_link_idx
        return _clearance(np.ascontiguousarray(particles[:, 0]),
                          np.ascontiguousarray(particles[:, 1]), view.pad_centers,
                          self._reach + PAD_RADIUS, self._reach, view.target_rotations[k],
                          view.target_positions[k], self._link_half[self._finger_links])

    def finger_clearance(self, particles, view: HandView) -> np.ndarray:
        """(N, 2) [m]: `clearance` to each finger alone (column 0 the left finger's pad and
        links, 1 the right's)."""
        x = np.ascontiguousarray(particles[:, 0])
        y = np.ascontiguousarray(particles[:, 1])
        out = np.empty((len(x), 2))
        k = self._finger_link_idx
        half = self._link_half[self._finger_links]
        for f in range(2):
            mine = self._link_finger == f
            out[:, f] = _clearance(x, y, np.ascontiguousarray(view.pad_centers[f:f + 1]),
                                   self._reach + PAD_RADIUS, self._reach,
                                   np.ascontiguousarray(view.target_rotations[k[mine]]),
                                   np.ascontiguousarray(view.target_positions[k[mine]]),
                                   np.ascontiguousarray(half[mine]))
        return out

    def penetrating(self, particles, view: HandView) -> np.ndarray:
        """(N,) bool: the particle's footprint overlaps a pad or finger link (planar check)."""
        k = self._link_idx
        return _penetrating(np.ascontiguousarray(particles[:, 0]),
                            np.ascontiguousarray(particles[:, 1]), view.pad_centers, self._radius + PAD_RADIUS
                            - PENETRATION_TOLERANCE, self._radius - PENETRATION_TOLERANCE,
                            view.target_rotations[k], view.target_positions[k],
                            self._link_half)


@numba.njit(**NJIT)
def _reachable_beams(particles, o, d, z_obj, bound_radius):
    """Indices of the beams whose half-line passes within the object's bounding sphere (radius
    `bound_radius` about (x, y, z_obj)) of some particle: the cloud's bounding box's circle
    (centre c, radius rho) widens the sphere. Exact culling: the others would miss."""
    lo_x, lo_y = np.inf, np.inf
    hi_x, hi_y = -np.inf, -np.inf
    for i in range(particles.shape[0]):
        lo_x, hi_x = min(lo_x, particles[i, 0]), max(hi_x, particles[i, 0])
        lo_y, hi_y = min(lo_y, particles[i, 1]), max(hi_y, particles[i, 1])
    cx, cy, cz = 0.5 * (lo_x + hi_x), 0.5 * (lo_y + hi_y), z_obj
    reach = bound_radius + 0.5 * math.hypot(hi_x - lo_x, hi_y - lo_y) + 1e-6
    keep = np.empty(o.shape[0], np.int64)
    n = 0
    for j in range(o.shape[0]):
        wx, wy, wz = cx - o[j, 0], cy - o[j, 1], cz - o[j, 2]
        s = max(wx * d[j, 0] + wy * d[j, 1] + wz * d[j, 2], 0.0)
        ex, ey, ez = wx - s * d[j, 0], wy - s * d[j, 1], wz - s * d[j, 2]
        if ex * ex + ey * ey + ez * ez <= reach * reach:
            keep[n] = j
            n += 1
    return keep[:n]


@numba.njit(**NJIT)
def _object_readings(t_obj, cols, t_hand, offset, no_target_beyond, z_max, min_range):
    """Readings [mm] (8, N) from the object hits t_obj (len(cols), N) [m] of beams `cols` and
    the hand hits t_hand (8,) [m] (the nearer wins), each beam's range offset (8,) [m] added
    as the sensor adds it, as the device reports them (far or none: z_max; near: the minimum
    range); on_object (8, N): the beam ends on the object within the no-target distance;
    z_hand (8,): each beam's reading without the object."""
    m, n = t_hand.shape[0], t_obj.shape[1]
    z = np.empty((m, n))
    on = np.zeros((m, n), np.bool_)
    z_hand = np.empty(m)
    for j in range(m):
        z_hand[j] = _reading_mm(t_hand[j] + offset[j], no_target_beyond, z_max, min_range)
        z[j, :] = z_hand[j]
    for k in range(cols.shape[0]):
        j = cols[k]
        th = t_hand[j]
        for i in range(n):
            t = t_obj[k, i]
            if t < th:
                t = t + offset[j]
                z[j, i] = _reading_mm(t, no_target_beyond, z_max, min_range)
                on[j, i] = t * 1000.0 <= no_target_beyond
    return z, on, z_hand


@numba.njit(**NJIT)
def _reading_mm(t, no_target_beyond, z_max, min_range):
    """Distance t [m] -> device reading [mm]: far or none -> z_max, near -> the minimum range."""
    z = t * 1000.0
    if not z <= no_target_beyond:
        z = z_max
    return z if z >= min_range else min_range


@numba.njit(**NJIT)
def _penetrating(x, y, pad_centers, r_pad, r_link, link_R, link_pos, link_half):
    """`BeamSensorModel.penetrating`'s loops over the particles at (x, y) (N,) each: footprints
    (radius r + pad radius - tolerance about the pad centres, r - tolerance beyond the link
    boxes' half sizes)."""
    n = x.shape[0]
    bad = np.zeros(n, np.bool_)
    rp2 = r_pad * r_pad
    for c in range(pad_centers.shape[0]):
        cx, cy = pad_centers[c, 0], pad_centers[c, 1]
        for i in range(n):
            dx = x[i] - cx
            dy = y[i] - cy
            bad[i] |= dx * dx + dy * dy < rp2
    if not r_link > 0:
        return bad
    rl2 = r_link * r_link
    for k in range(link_pos.shape[0]):
        px, py = link_pos[k, 0], link_pos[k, 1]
        r00, r10, r01, r11 = link_R[k, 0, 0], link_R[k, 1, 0], link_R[k, 0, 1], link_R[k, 1, 1]
        hx, hy = link_half[k, 0], link_half[k, 1]
        for i in range(n):
            wx = x[i] - px
            wy = y[i] - py
            ex = abs(wx * r00 + wy * r10) - hx
            ey = abs(wx * r01 + wy * r11) - hy
            ex = 0.0 if ex < 0.0 else ex  # np.maximum(ex, 0): NaN stays NaN
            ey = 0.0 if ey < 0.0 else ey
            bad[i] |= ex * ex + ey * ey < rl2
    return bad


@numba.njit(**NJIT)
def _clearance(x, y, pad_centers, r_pad, r_link, link_R, link_pos, link_half):
    """`BeamSensorModel.clearance`'s loops over the particles at (x, y) (N,) each: the distance
    to the nearest pad centre less r_pad, or to the nearest link box (half sizes link_half in
    its own frame) less r_link (inf with neither). Squared distances are compared, one square
    root per group and particle."""
    n = x.shape[0]
    gap = np.full(n, np.inf)
    for i in range(n):
        d2 = np.inf
        for c in range(pad_centers.shape[0]):
            dx = x[i] - pad_centers[c, 0]
            dy = y[i] - pad_centers[c, 1]
            d2 = min(d2, dx * dx + dy * dy)
        if pad_centers.shape[0]:
            gap[i] = math.sqrt(d2) - r_pad
        e2 = np.inf
        for k in range(link_pos.shape[0]):
            wx = x[i] - link_pos[k, 0]
            wy = y[i] - link_pos[k, 1]
            ex = max(abs(wx * link_R[k, 0, 0] + wy * link_R[k, 1, 0]) - link_half[k, 0], 0.0)
            ey = max(abs(wx * link_R[k, 0, 1] + wy * link_R[k, 1, 1]) - link_half[k, 1], 0.0)
            e2 = min(e2, ex * ex + ey * ey)
        if link_pos.shape[0]:
            gap[i] = min(gap[i], math.sqrt(e2) - r_link)
    return gap


def _bounding_radius(target) -> float:
    """Radius [m] of a sphere about the shape's centre that contains it."""
    dims = np.asarray(target.dims, float)
    if target.kind == "sphere":
        return float(dims[0])
    if target.kind == "cylinder":
        return float(np.hypot(dims[0], 0.5 * dims[1]))
    if target.kind == "capsule":
        return float(dims[0] + 0.5 * dims[1])
    if target.kind == "box":
        return float(0.5 * np.linalg.norm(dims))
    return float("inf")  # halfspace: unbounded
