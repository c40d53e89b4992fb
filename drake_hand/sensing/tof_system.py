"""The simulated ToF sensors: eight VL6180X beams cast against the scene at 30 Hz."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_hand.scenario import ToFConfig
from drake_hand.sensing.beams import BeamGeometry, cast_beams
from drake_hand.sensing.vl6180x import readings_from_distances

NUM_BEAMS = 8


class ToFSensorSystem(LeafSystem):
    """Eight ToF modules. Reads poses and shapes from SceneGraph; nothing on `self` changes.

    Input `query_object`. Outputs (all held between the periodic samples):
      `range_measured` (8, mm): readings per the VL6180X model (noise, glitches, 255 = none);
      `range_true` (8, mm): noise-free distance to the nearest hit, inf -> 255;
      `status` (8): VL6180X range status codes;
      `beam_origins` (24) and `beam_hits` (24): W-frame points (m) for drawing the beams.
    The beams are `beams` turned by `cfg.mount_error_deg` (the modules as mounted; the
    estimator's model keeps the design's directions). The noise stream is a pure function of
    (seed, sample count), so runs are reproducible and the only state is the sample counter in
    the Context.
    """

    def __init__(self, beams: BeamGeometry, cfg: ToFConfig):
        super().__init__()
        self._beams = beams.with_mount_errors(cfg.mount_error_deg)  # the modules as mounted
        self._cfg = cfg
        self._cone = np.deg2rad(cfg.cone_half_angle_deg)
        self._offset_mm = (np.asarray(cfg.offset_mm, float) if cfg.offset_mm
                           else np.zeros(NUM_BEAMS))
        self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))
        full = np.full(NUM_BEAMS, 255.0)
        self._measured = self.DeclareDiscreteState(BasicVector(full))
        self._true = self.DeclareDiscreteState(BasicVector(full))
        self._status = self.DeclareDiscreteState(BasicVector(np.full(NUM_BEAMS, 7.0)))
        self._origins = self.DeclareDiscreteState(BasicVector(np.zeros(3 * NUM_BEAMS)))
        self._hits = self.DeclareDiscreteState(BasicVector(np.zeros(3 * NUM_BEAMS)))
        self._tick = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / cfg.rate_hz, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)
        self.DeclareStateOutputPort("range_measured", self._measured)
        self.DeclareStateOutputPort("range_true", self._true)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclareStateOutputPort("beam_origins", self._origins)
        self.DeclareStateOutputPort("beam_hits", self._hits)

    def true_distances(self, query_object):
        """(t (8,) m, origins (8,3), hit directions (8,3)) for the current scene."""
        o, d = self._beams.rays_from_query(query_object)
        R, p = self._beams.target_poses_from_query(query_object)
        t, d_hit = cast_beams(o, d, self._beams.targets, R, p, self._beams.sensor_groups,
                              self._cone, self._cfg.cone_rays)
        return t, o, d_hit

    def _sample(self, context, discrete_state):
        cfg = self._cfg
        query = self.get_input_port(0).Eval(context)
        t, o, d_hit = self.true_distances(query)
        tick = int(context.get_discrete_state(self._tick).get_value()[0])
        rng = np.random.default_rng([cfg.seed, tick])
        d_mm = t * 1000.0
        z, status = readings_from_distances(
            d_mm + self._offset_mm, rng, noise_std_mm=cfg.noise_std_mm, glitch_probability=cfg.glitch_probability,
            min_range_mm=cfg.min_range_mm, max_range_mm=cfg.max_range_mm,
            no_target_beyond_mm=cfg.no_target_beyond_mm, mode=cfg.mode,
            d_tact_max_mm=cfg.d_tact_max_mm)
        visible = np.isfinite(t) & (d_mm <= cfg.no_target_beyond_mm)
        length = np.where(visible, t, 0.0)
        discrete_state.get_mutable_vector(self._measured).SetFromVector(z)
        discrete_state.get_mutable_vector(self._true).SetFromVector(np.where(np.isfinite(d_mm), np.minimum(d_mm, 255.0), 255.0))
        discrete_state.get_mutable_vector(self._status).SetFromVector(status.astype(float))
        discrete_state.get_mutable_vector(self._origins).SetFromVector(o.reshape(-1))
        discrete_state.get_mutable_vector(self._hits).SetFromVector((o + length[:, None] * d_hit).reshape(-1))
        discrete_state.get_mutable_vector(self._tick).SetFromVector([tick + 1])
        return EventStatus.Succeeded()
