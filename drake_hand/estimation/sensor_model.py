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

import numpy as np

from drake_hand.geometry.raycast import cast, ray_box, ray_cylinder
from drake_hand.hand.kinematics import PAD_RADIUS, FingertipKinematics, planar_radius
from drake_hand.hand.models import object_half_height
from drake_hand.hand.plant import make_hand_plant
from drake_hand.scenario import Scenario
from drake_hand.sensing.beams import BeamGeometry, cast_beams, object_target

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
        tof = scenario.tof
        self._cone = float(np.deg2rad(cone_half_angle_deg))
        self._cone_rays = int(cone_rays)
        self._use_cone = self._cone > 0 and self._cone_rays > 1
        self._min_range = float(tof.min_range_mm)
        self._no_target_beyond = float(min(tof.no_target_beyond_mm, tof.max_range_mm))

        plant, sg, h, diagram = make_hand_plant(scenario, with_object=False, with_table=True)
        self._plant, self._hand_diagram, self._h = plant, diagram, h
        # A forward-kinematics workspace: hand_view() sets every position it reads, so no
        # value carries from one call to the next.
        self._fk_context = plant.CreateDefaultContext()
        self._beams = BeamGeometry.from_plant(plant, sg, h)
        self._obj_target = object_target(obj.shape)
        # Penetration model: pads (module-arc centres on the tips) and the finger link boxes.
        kin = FingertipKinematics.make(scenario)
        self._tip_bodies = [plant.GetBodyByName(f"{s}_tip", h.hand) for s in ("left", "right")]
        self._pad_in_tip = kin.pad_center_in_tip
        link_idx, link_half = [], []
        for k, t in enumerate(self._beams.targets):
            body = plant.get_body(self._beams.target_bodies[k])
            if (t.kind == "box" and body.model_instance() == h.hand
                    and "spool" not in body.name()):
                link_idx.append(k)
                link_half.append(0.5 * np.array(t.dims[:2]))
        self._link_idx = np.array(link_idx, int)
        self._link_half = np.array(link_half).reshape(-1, 2)
        # Hand-geometry casting batched by kind (one ray_box / ray_cylinder call each).
        kinds = np.array([t.kind for t in self._beams.targets])
        groups = np.array([t.group for t in self._beams.targets])
        self._box_idx = np.flatnonzero(kinds == "box")
        self._cyl_idx = np.flatnonzero(kinds == "cylinder")
        self._other_idx = np.flatnonzero((kinds != "box") & (kinds != "cylinder"))
        dims = [t.dims for t in self._beams.targets]
        self._box_size = np.array([dims[k] for k in self._box_idx]).reshape(-1, 3).T[:, :, None]
        cyl = np.array([dims[k] for k in self._cyl_idx]).reshape(-1, 2)
        self._cyl_r, self._cyl_l = cyl[:, 0:1], cyl[:, 1:2]
        # (K, 8) True where target k is the beam's own fingertip (ignored, as in the sensor).
        self._excluded = groups[:, None] == self._beams.sensor_groups[None, :]

    def hand_view(self, q6) -> HandView:
        """The hand at joints q6 (6, rad): beams, hand hits, geometry poses, pad centres."""
        p, ctx = self._plant, self._fk_context
        q = p.GetPositions(ctx)
        q[self._h.joint_q_index] = q6
        p.SetPositions(ctx, q)
        o, d = self._beams.rays_from_plant(p, ctx)
        R, pos = self._beams.target_poses_from_plant(p, ctx)
        if self._use_cone:
            t_hand, _ = cast_beams(o, d, self._beams.targets, R, pos, self._beams.sensor_groups,
                                   self._cone, self._cone_rays)
        else:
            t_hand = self._cast_hand(o, d, R, pos)
        pads = np.array([(p.EvalBodyPoseInWorld(ctx, body) @ c_tip)[:2]
                         for body, c_tip in zip(self._tip_bodies, self._pad_in_tip)])
        return HandView(o, d, t_hand, R, pos, pads)

    def _cast_hand(self, o, d, R, pos) -> np.ndarray:
        """Nearest hand/table hit (8,) [m]: `cast`'s result, batched by primitive kind."""
        t = np.full((len(self._beams.targets), o.shape[0]), np.inf)
        if len(self._box_idx):
            b = self._box_idx
            t[b] = ray_box(o[None], d[None], R[b][:, None], pos[b][:, None], self._box_size)
        if len(self._cyl_idx):
            c = self._cyl_idx
            t[c] = ray_cylinder(o[None], d[None], R[c][:, None], pos[c][:, None],
                                self._cyl_r, self._cyl_l)
        for k in self._other_idx:
            t[k] = cast(o, d, [self._beams.targets[k]], [R[k]], [pos[k]])
        t[self._excluded] = np.inf
        return t.min(axis=0)

    def expected_readings(self, particles, view: HandView) -> np.ndarray:
        """z* (N, 8) [mm] for particles (N, D), as the VL6180X would report them (no noise)."""
        o, d, t_hand = view.origins, view.directions, view.hand_hit
        n = particles.shape[0]
        p = np.empty((n, 1, 3))
        p[:, 0, 0] = particles[:, 0]
        p[:, 0, 1] = particles[:, 1]
        p[:, 0, 2] = self._z_obj
        if self._obj_target.kind == "box":
            th = particles[:, 2] if self.D == 3 else np.full(n, self._fixed_yaw)
            c, s = np.cos(th), np.sin(th)
            R = np.zeros((n, 1, 3, 3))
            R[:, 0, 0, 0] = c
            R[:, 0, 0, 1] = -s
            R[:, 0, 1, 0] = s
            R[:, 0, 1, 1] = c
            R[:, 0, 2, 2] = 1.0
        else:  # rotationally symmetric about z: yaw does not change the hits
            R = np.eye(3)[None, None]
        if self._use_cone:  # the sensor's conic field of view: nearest hit of the cone's rays
            t, _ = cast_beams(o[None], d[None], [self._obj_target], [R[..., None, :, :]],
                              [p[..., None, :]], np.full(o.shape[0], -999), self._cone,
                              self._cone_rays)
        else:
            t = cast(o[None], d[None], [self._obj_target], [R], [p])
        np.minimum(t, t_hand, out=t)
        z = t * 1000.0
        z[~(z <= self._no_target_beyond)] = self._z_max
        np.maximum(z, self._min_range, out=z)
        return z

    def penetrating(self, particles, view: HandView) -> np.ndarray:
        """(N,) bool: the particle's footprint overlaps a pad or finger link (planar check)."""
        xy = particles[:, :2]
        tol = PENETRATION_TOLERANCE
        bad = np.zeros(xy.shape[0], bool)
        R, pos = view.target_rotations, view.target_positions
        r_pad = self._radius + PAD_RADIUS - tol
        for c in view.pad_centers:
            dx = xy[:, 0] - c[0]
            dy = xy[:, 1] - c[1]
            bad |= dx * dx + dy * dy < r_pad * r_pad
        r_link = self._radius - tol
        if r_link > 0:
            for k, half in zip(self._link_idx, self._link_half):
                Rk = R[k][:2, :2]
                w = xy - pos[k][:2]
                u = np.abs(w @ Rk)  # coordinates in the box frame
                ex = np.maximum(u[:, 0] - half[0], 0.0)
                ey = np.maximum(u[:, 1] - half[1], 0.0)
                bad |= ex * ex + ey * ey < r_link * r_link
        return bad
