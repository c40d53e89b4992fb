"""The particle filter (paper Sec. III-C, IV-A/B) as a Drake LeafSystem: `ParticleFilterEstimator`.

State x = (x, y) of the object's axis in W [m] (`estimator.state: xy`, the paper's) or
(x, y, theta) (`xytheta`). Every 1 / update_rate_hz s (periodic unrestricted update):

1. motion model: every particle moves by the expected object displacement for the executed
   action plus zero-mean Gaussian noise (`motion_noise_std`, applied at every update: holding
   still is an action too, and the noise keeps the filter from collapsing). The displacement is
   the `predicted_object_displacement` input (2, m per control period, e.g. the MPPI's) scaled to
   the update period when that port is connected, otherwise `ObjectMotionModel` (motion_model.py)
   replays the measured joint motion since the last update in a hand + object plant, started at
   the current estimate. Beyond the paper (`estimator.motion_mixture`), a share of the particles
   stays put instead ("the object did not move": held by friction while the fingers work),
   fixed or adapted to the posterior weight of the particles that stayed; or
   (`estimator.motion_contact_gate_mm`) the particles that no finger touches take neither the
   displacement nor the noise while the mean estimate is touched (`untouched`); or
   (`estimator.still_noise_scale`) the noise shrinks at updates where no joint moved; or
   (`estimator.motion_noise_floor`) it grows with the expected displacement from a floor; or
   (`estimator.motion_spread_cap_mm`) the noise widens the cloud at most to a cap
   (`capped_spread`).
2. sensor model (exactly the paper's, `pf_core.beam_log_likelihood`): z*_ij from the hand's
   forward kinematics at the MEASURED joints (a private hand + table plant), the object's shape
   cast at every particle pose (one vectorized call, particles x beams) with the one ray caster
   (`drake_hand.geometry.raycast`, as the simulated sensor), min with the hand-geometry hits
   (other finger, palm); misses and hits beyond the module's no-target distance read 255
   (z_max), hits closer than its minimum range read the minimum range (as the device reports).
   Tactile mode truncates measured and expected readings at d_tact_max (18 mm).
   Bad readings (NaN, inf, < 0, > z_max) are skipped per beam and counted.
3. particles whose footprint would penetrate a fingertip pad (circle of PAD_RADIUS about the
   module-arc centre) or a finger link (planar box) by more than PENETRATION_TOLERANCE get zero
   weight (`reject_penetrating`). Beyond the paper (`estimator.still_contact_mm`), while no
   joint moves, so do the particles that left a finger the estimate touched
   (`off_contact`): a finger that did not move keeps touching the object
   (`estimator.still_contact_after_s`: once the hand has been still that long).
4. systematic resampling when ESS < resample_ess_fraction * N, optionally followed by a
   roughening jitter (the constructor's `roughening_std`, m; none by default: the motion noise
   of the next update spreads the copies).
   If every weight vanishes, the particles are re-initialised around the last estimate
   (initial_std) and a warning is logged.

`fiducial` mode is the paper's ground-truth baseline: it reads `object_pose_true` (the only
mode that does) and reports it plus Gaussian noise of `fiducial_noise_std`.

All mutable data (particles, log-weights, previous joints, counters, RNG step counter) is in the
Context's abstract state; the system keeps only constant models and scratch plant contexts.
"""

from __future__ import annotations

import dataclasses as dc
import logging

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_hand.estimation.motion_model import ObjectMotionModel, joints_still_threshold
from drake_hand.estimation.pf_core import (
    beam_log_likelihood,
    effective_sample_size,
    gather_jittered,
    reject_and_max,
    systematic_resample,
    tactile_truncate,
    validate_readings,
    weighted_mean_cov,
)
from drake_hand.estimation.sensor_model import PENETRATION_TOLERANCE, BeamSensorModel
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import planar_radius
from drake_hand.hand.plant import JOINT_NAMES
from drake_hand.scenario import Scenario
from drake_hand.sensing.tof_system import NUM_BEAMS

__all__ = ["ParticleFilterEstimator", "PFState", "make_estimator", "ESTIMATOR_NAME",
           "PENETRATION_TOLERANCE"]

log = logging.getLogger(__name__)

ESTIMATOR_NAME = "estimator"
NUM_JOINTS = len(JOINT_NAMES)
# With `sample_time` connected, the motion model replays the joints over the time between the
# two samples an update uses (a board report lost in between makes it two periods), at most
# this many update periods (a longer gap is a stale source: the hand is held).
MAX_REPLAY_PERIODS = 3


def same_sample(t0, t1, period: float):
    """Whether sample times t0 and t1 (s; scalars or arrays) are one sample read twice: two
    reads of the same board report differ by the jitter between the driver's clock reads
    (microseconds), successive samples by a `period`. False where either is NaN or infinite
    (no sample yet)."""
    return np.abs(np.asarray(t1, float) - np.asarray(t0, float)) < 0.25 * period


@dc.dataclass(frozen=True)
class PFState:
    """The estimator's abstract state (never mutated in place: every update makes a new one)."""

    particles: np.ndarray  # (N, D)
    log_w: np.ndarray  # (N,) normalised log-weights (log-sum-exp = 0)
    mean: np.ndarray  # (3,) x, y, theta
    cov: np.ndarray  # (3, 3)
    q_prev: np.ndarray  # (6,) measured joints at the last update (NaN before the first)
    step: int = 0  # updates done (also the RNG stream index)
    rejected: int = 0  # cumulative rejected beam readings
    resamples: int = 0
    reinits: int = 0
    penetrating: int = 0  # particles zeroed by the penetration check at the last update
    ess: float = 0.0
    last_displacement: np.ndarray = dc.field(default_factory=lambda: np.zeros(3))
    # Mixture motion model (estimator.motion_mixture): the share of particles that stays put
    # at an update that moves the object, and the posterior weight of those that stayed at the
    # last such update (NaN before one).
    stay_share: float = 0.0
    stay_weight: float = float("nan")
    # The `sample_time` of the readings the last update used (NaN: none, or not connected),
    # and the updates skipped because their readings were those again.
    sample_time: float = float("nan")
    repeated_samples: int = 0
    # estimator.still_contact_mm: whether each finger (left, right) touched the estimate at the
    # last update at which one of its joints moved; the particles zeroed at the last update for
    # leaving a touching finger; the updates in a row, up to the last, at which no joint moved
    # (`hand_still`).
    touching: tuple[bool, bool] = (False, False)
    off_contact: int = 0
    still_updates: int = 0


class ParticleFilterEstimator(LeafSystem):
    """Object pose particle filter. See the module docstring.

    Inputs: `joint_position_measured` (6, rad), `tof_range_measured` (8, mm),
    `predicted_object_displacement` (2, m per control period; optional), `object_pose_true`
    (3: x, y, theta; read only in fiducial mode), `sample_time` (1, s; optional: when the
    readings on the other inputs were taken, e.g. the board report's time on the hand, whose
    statuses are not in step with the filter; an update whose sample time is within a quarter
    period of the last update's is skipped and counted, so one sample is weighed once).
    Outputs: `object_pose_estimated` (3), `object_pose_covariance` (9, row-major 3x3),
    `particles` (abstract (N, D) array), `rejected_readings` (1), `effective_sample_size` (1,
    at the last update, before resampling), `beams_on_object` (1: beams whose expected reading
    at the estimate ends on the object, see `beams_on_object`).
    """

    def __init__(self, scenario: Scenario, *, motion_model=None, roughening_std=None,
                 update_offset: float = 1e-3, initial_pose=None,
                 cone_half_angle_deg: float | None = None, cone_rays: int | None = None):
        super().__init__()
        cfg = scenario.estimator
        self._scenario = scenario
        self._cfg = cfg
        self.mode = cfg.sensing
        self.N = int(cfg.num_particles)
        self.D = 2 if cfg.state == "xy" else 3
        self.period = 1.0 / cfg.update_rate_hz
        self._control_period = 1.0 / scenario.controller.rate_hz
        obj = scenario.object
        self._initial_pose = np.array(
            list(obj.initial_xy) + [obj.initial_theta] if initial_pose is None else initial_pose,
            float)
        self._radius = planar_radius(obj.shape)
        self._init_std = np.asarray(cfg.initial_std, float)[: self.D]
        self._motion_std = np.asarray(cfg.motion_noise_std, float)[: self.D]
        self._rough_std = np.ascontiguousarray(
            (np.zeros(3) if roughening_std is None
             else np.broadcast_to(np.asarray(roughening_std, float), (3,)))[: self.D])
        self._roughen = bool(np.any(self._rough_std > 0))
        # Beam model: infinitesimal beams (the paper's) unless a cone is asked for, here or in
        # the scenario (`estimator.cone_half_angle_deg` / `cone_rays`).
        self._sensor = BeamSensorModel(
            scenario, self.D, self._initial_pose[2],
            cfg.cone_half_angle_deg if cone_half_angle_deg is None else cone_half_angle_deg,
            cfg.cone_rays if cone_rays is None else cone_rays)

        self._mixture = cfg.motion_mixture
        self._initial_stay_share = 0.0 if self._mixture == "none" else float(cfg.stay_share)
        self._stay_bounds = tuple(float(v) for v in cfg.stay_share_bounds)
        self._contact_gate = float(cfg.motion_contact_gate_mm) * 1e-3  # m
        self._still_noise_scale = float(cfg.still_noise_scale)
        self._still_threshold = joints_still_threshold(scenario)
        self._noise_floor = float(cfg.motion_noise_floor)
        self._spread_cap = float(cfg.motion_spread_cap_mm) * 1e-3  # m
        self._still_contact = float(cfg.still_contact_mm) * 1e-3  # m
        self._still_contact_after = float(cfg.still_contact_after_s)
        self._motion = motion_model
        if self._motion is None and self.mode != "fiducial":
            self._motion = ObjectMotionModel(scenario)

        # Ports.
        self._q_port = self.DeclareVectorInputPort("joint_position_measured", NUM_JOINTS)
        self._z_port = self.DeclareVectorInputPort("tof_range_measured", NUM_BEAMS)
        self._disp_port = self.DeclareVectorInputPort("predicted_object_displacement", 2)
        self._true_port = self.DeclareVectorInputPort("object_pose_true", 3)
        self._sample_time_port = self.DeclareVectorInputPort("sample_time", 1)
        self._state_idx = self.DeclareAbstractState(AbstractValue.Make(self.initial_state(0)))
        ticket = {self.abstract_state_ticket(self._state_idx)}
        self.DeclareVectorOutputPort("object_pose_estimated", 3, self._calc_pose,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("object_pose_covariance", 9, self._calc_cov,
                                     prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort(
            "particles", lambda: AbstractValue.Make(np.zeros((self.N, self.D))),
            self._calc_particles, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("rejected_readings", 1, self._calc_rejected,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("effective_sample_size", 1, self._calc_ess,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("beams_on_object", 1, self._calc_beams_on_object,
                                     prerequisites_of_calc=ticket)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_init)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.period, update_offset, self._on_update)
        if self.mode != "fiducial":
            self._compile_kernels()

    def _compile_kernels(self) -> None:
        """Runs one sensor update and one resampling on the initial particles at the preset
        grasp (results discarded), so that numba compiles its kernels, or loads them from its
        cache, here and not in the first periodic update: on a fresh install that takes seconds,
        which on the hand would stall the Diagram past the driver's watchdog."""
        s0 = self.initial_state(0)
        self.sensor_update(s0, preset_grasp(self._scenario), np.full(NUM_BEAMS, 100.0),
                           np.random.default_rng(0))
        systematic_resample(np.full(self.N, 1.0 / self.N), np.random.default_rng(0))

    # ------------------------------------------------------------------ pure filter API
    def initial_state(self, reinits: int = 0, around=None, base: PFState | None = None) -> PFState:
        """Particles ~ N(around (default: the scenario's initial pose), initial_std)."""
        center = self._initial_pose if around is None else np.asarray(around, float)
        rng = np.random.default_rng([self._cfg.seed, 1_000_003, reinits,
                                     0 if base is None else base.step])
        particles = center[: self.D] + rng.normal(size=(self.N, self.D)) * self._init_std
        log_w = np.full(self.N, -np.log(self.N))
        mean, cov = self._moments(particles, np.full(self.N, 1.0 / self.N))
        kw = {} if base is None else dict(step=base.step, rejected=base.rejected,
                                           resamples=base.resamples, q_prev=base.q_prev,
                                           sample_time=base.sample_time,
                                           repeated_samples=base.repeated_samples)
        kw.setdefault("q_prev", np.full(NUM_JOINTS, np.nan))
        kw["stay_share"] = (self._initial_stay_share if base is None else base.stay_share)
        return PFState(particles=particles, log_w=log_w, mean=mean, cov=cov, reinits=reinits,
                       ess=float(self.N), **kw)

    def _moments(self, particles, w):
        mean, cov = weighted_mean_cov(particles, w)
        m3 = np.array([mean[0], mean[1], mean[2] if self.D == 3 else self._initial_pose[2]])
        c3 = np.zeros((3, 3))
        c3[: self.D, : self.D] = cov
        return m3, c3

    def sensor_update(self, s: PFState, q6, z_raw, rng, *, particles=None, log_w=None,
                      stayed=None, view=None):
        """Weights from the readings, penetration check, resampling. Returns a new PFState.

        `stayed` (N,) bool: the particles that the mixture motion model left in place (see
        `predict`); with `motion_mixture: adaptive` the stay share becomes their posterior
        weight. `view`: the sensor model's `hand_view(q6)`, when the caller has it."""
        cfg = self._cfg
        particles = s.particles if particles is None else particles
        log_w = s.log_w if log_w is None else log_w
        z, valid, n_rej = validate_readings(np.asarray(z_raw, float).reshape(-1), cfg.z_max_mm)
        q6 = np.asarray(q6, float)
        if not np.all(np.isfinite(q6)):
            log.warning("estimator: non-finite joint measurement %s; skipping the update", q6)
            return dc.replace(s, particles=particles, log_w=log_w, rejected=s.rejected + n_rej)
        view = self._sensor.hand_view(q6) if view is None else view
        z_exp, (z_hand, on_object) = self._sensor.expected_readings(
            particles, view, with_object_mask=True)
        if self.mode == "tactile":
            z = tactile_truncate(z, cfg.d_tact_max_mm)
            z_exp = tactile_truncate(z_exp, cfg.d_tact_max_mm)
            z_hand = tactile_truncate(z_hand, cfg.d_tact_max_mm)
        # Entries off the object equal the beam's hand reading: evaluated once per beam.
        new_log_w = log_w + beam_log_likelihood(z, z_exp, cfg.sigma_mm, cfg.w1, cfg.w2,
                                                cfg.z_max_mm, valid_mask=valid,
                                                shared=(z_hand, on_object))
        # Penetrating particles get zero weight. When every hypothesis overlaps a finger, the
        # particles lag the fingers (the motion model under-predicted a push): the sensor
        # weights are kept for this step instead of discarding the whole set, which would
        # re-initialise around the same wrong mean.
        pen = (self._sensor.penetrating(particles, view) if cfg.reject_penetrating
               else np.zeros(len(new_log_w), bool))
        reject, n_off = pen, 0
        if self._still_contact > 0:
            off = self.off_contact(s, q6, particles, view)
            if off.any() and not np.all(pen | off):
                reject, n_off = pen | off, int(off.sum())
        _, m = reject_and_max(new_log_w, reject)
        n_pen = int(np.count_nonzero(pen))
        counters = dict(rejected=s.rejected + n_rej, penetrating=n_pen, q_prev=q6.copy())
        if self._still_contact > 0:
            counters["off_contact"] = n_off
        if not np.isfinite(m):
            log.warning("estimator: all particle weights vanished at step %d (%d penetrating); "
                        "re-initialising around the last estimate %s", s.step, n_pen,
                        np.round(s.mean, 4))
            fresh = self.initial_state(s.reinits + 1, around=s.mean,
                                       base=dc.replace(s, **counters))
            return fresh
        w = np.exp(new_log_w - m)
        w /= w.sum()
        ess = effective_sample_size(w)
        mean, cov = self._moments(particles, w)
        if self._still_contact > 0:
            counters["touching"] = self.touching_fingers(s, q6, mean, view)
            counters["still_updates"] = s.still_updates + 1 if self.hand_still(s, q6) else 0
        if stayed is not None:
            counters["stay_weight"] = float(w[stayed].sum())
            if self._mixture == "adaptive":
                counters["stay_share"] = float(np.clip(counters["stay_weight"],
                                                       *self._stay_bounds))
        resamples = s.resamples
        if ess < cfg.resample_ess_fraction * self.N:
            idx = systematic_resample(w, rng)
            if self._roughen:
                particles = gather_jittered(particles, idx, rng.normal(size=particles.shape),
                                            self._rough_std)
            else:
                particles = particles[idx]
            new_log_w = np.full(self.N, -np.log(self.N))
            resamples += 1
        else:
            with np.errstate(divide="ignore"):
                new_log_w = np.log(w)
        return dc.replace(s, particles=particles, log_w=new_log_w, mean=mean, cov=cov, ess=ess,
                          resamples=resamples, **counters)

    def predict(self, s: PFState, q6, rng, displacement=None, duration: float | None = None,
                view=None):
        """Motion model: returns (particles moved by the displacement + noise, displacement,
        stayed). `duration` (s, default the update period) is the time the joints took from
        `s.q_prev` to `q6`, over which the motion model replays them. With a mixture
        (`estimator.motion_mixture` not "none") and a non-zero displacement, each particle stays
        put with probability `s.stay_share` (`stayed`, (N,) bool; None otherwise); the noise
        applies to all. With `estimator.motion_contact_gate_mm` > 0, the particles `untouched`
        returns keep their place (neither displacement nor noise); with
        `estimator.still_noise_scale` below 1 the noise is scaled by it when the hand is still
        (`hand_still`); with `estimator.motion_noise_floor` below 1 by `noise_share`; with
        `estimator.motion_spread_cap_mm` > 0 the moved cloud is drawn toward its mean by
        `capped_spread`. `view` as `sensor_update`'s."""
        q6 = np.asarray(q6, float)
        if displacement is None:
            if self._motion is not None and np.all(np.isfinite(s.q_prev)):
                displacement = self._motion.displacement(
                    s.q_prev, q6, s.mean, self.period if duration is None else duration)
            else:
                displacement = np.zeros(3)
        disp = np.zeros(3)
        disp[: len(displacement)] = displacement
        if not np.all(np.isfinite(disp)):
            disp[:] = 0.0
        std = self._motion_std
        if self._still_noise_scale != 1.0 and self.hand_still(s, q6):
            std = std * self._still_noise_scale
        if self._noise_floor != 1.0:
            std = std * self.noise_share(disp)
        particles = s.particles + disp[: self.D] + rng.normal(size=s.particles.shape) * std
        if self._spread_cap > 0:
            particles = self.capped_spread(s, particles)
        stayed = None
        if self._mixture != "none" and np.any(disp != 0.0):
            stayed = rng.random(self.N) < s.stay_share
            particles[stayed] -= disp[: self.D]
        if self._contact_gate > 0:
            held = self.untouched(s, q6, view)
            particles[held] = s.particles[held]
        if self.D == 3:
            particles[:, 2] = (particles[:, 2] + np.pi) % (2 * np.pi) - np.pi
        return particles, disp, stayed

    def noise_share(self, displacement) -> float:
        """The share of motion_noise_std that `estimator.motion_noise_floor` applies at an
        update whose expected displacement (m, W) is `displacement`: the floor, rising linearly
        with the displacement's planar length to 1 at motion_noise_std's x entry."""
        d, s = float(np.hypot(displacement[0], displacement[1])), self._cfg.motion_noise_std[0]
        ramp = min(1.0, d / s) if s > 0 else 1.0
        return self._noise_floor + (1.0 - self._noise_floor) * ramp

    def capped_spread(self, s: PFState, moved) -> np.ndarray:
        """`moved` (N, D: `s.particles` plus displacement and noise) drawn toward its weighted
        mean (the weights of `s`) along x and along y, so that the weighted variance is at most
        the larger of the cap's square and the variance before the move
        (`estimator.motion_spread_cap_mm`): the noise alone widens the cloud up to the cap, and
        a cloud the readings left wider only keeps its width. The mean and the angle are
        kept."""
        w = np.exp(s.log_w - np.max(s.log_w))
        w /= w.sum()
        before = w @ (s.particles - w @ s.particles) ** 2
        mean = w @ moved
        var = w @ (moved - mean) ** 2
        limit = np.maximum(before[:2], self._spread_cap ** 2)
        scale = np.sqrt(np.minimum(1.0, limit / np.maximum(var[:2], 1e-300)))
        out = moved.copy()
        out[:, :2] = mean[:2] + (moved[:, :2] - mean[:2]) * scale
        return out

    def hand_still(self, s: PFState, q6) -> bool:
        """No finger joint moved by more than the encoders' still threshold since the last
        update (`s.q_prev`; False before the first)."""
        return bool(np.all(np.isfinite(s.q_prev))
                    and np.max(np.abs(np.asarray(q6, float) - s.q_prev)) <= self._still_threshold)

    def untouched(self, s: PFState, q6, view=None) -> np.ndarray:
        """(N,) bool: the particles that `estimator.motion_contact_gate_mm` holds in place at
        joints q6: those farther than the gate from every pad and finger link, when the mean
        estimate is within it (no particle otherwise). `view` as `sensor_update`'s."""
        sensor, gate = self._sensor, self._contact_gate
        view = sensor.hand_view(q6) if view is None else view
        if not sensor.clearance(np.asarray(s.mean, float)[None, :2], view)[0] <= gate:
            return np.zeros(self.N, bool)
        return sensor.clearance(s.particles, view) > gate

    def fingers_moved(self, s: PFState, q6) -> tuple[bool, bool]:
        """Whether any joint of each finger (left, right) moved by more than the encoders'
        still threshold since the last update (both True before the first)."""
        if not np.all(np.isfinite(s.q_prev)):
            return True, True
        move = np.abs(np.asarray(q6, float) - s.q_prev).reshape(2, -1).max(axis=1)
        return bool(move[0] > self._still_threshold), bool(move[1] > self._still_threshold)

    def touching_fingers(self, s: PFState, q6, mean, view) -> tuple[bool, bool]:
        """`PFState.touching` after an update to `mean` at joints q6: for a finger that moved
        (`fingers_moved`), whether the mean's footprint is within `estimator.still_contact_mm`
        of it; for one that did not, its flag in `s`."""
        moved = self.fingers_moved(s, q6)
        if not any(moved):
            return s.touching
        gap = self._sensor.finger_clearance(np.asarray(mean, float)[None, :2], view)[0]
        return tuple(bool(gap[f] <= self._still_contact) if m else bool(s.touching[f])
                     for f, m in enumerate(moved))

    def off_contact(self, s: PFState, q6, particles, view) -> np.ndarray:
        """(N,) bool: at an update at which no finger joint moved (`hand_still`), in a row
        of such updates that has lasted `estimator.still_contact_after_s`, the particles
        farther than `estimator.still_contact_mm` from a finger that touched the estimate
        (`s.touching`); no particle otherwise."""
        held = (s.still_updates + 1) * self.period >= self._still_contact_after - 1e-9
        if not any(s.touching) or not held or not self.hand_still(s, q6):
            return np.zeros(len(particles), bool)
        gap = self._sensor.finger_clearance(particles, view)
        return np.any(gap[:, list(s.touching)] > self._still_contact, axis=1)

    def step(self, s: PFState, q6, z_raw, displacement=None,
             duration: float | None = None) -> PFState:
        """One full filter update (motion + sensor + resampling); `duration` as `predict`'s."""
        rng = np.random.default_rng([self._cfg.seed, s.step + 1])
        q = np.asarray(q6, float)
        view = self._sensor.hand_view(q) if np.all(np.isfinite(q)) else None  # built once
        particles, disp, stayed = self.predict(s, q6, rng, displacement, duration, view)
        out = self.sensor_update(s, q6, z_raw, rng, particles=particles, stayed=stayed,
                                 view=view)
        return dc.replace(out, step=s.step + 1, last_displacement=disp)

    def fiducial_step(self, s: PFState, pose_true) -> PFState:
        rng = np.random.default_rng([self._cfg.seed, s.step + 1])
        sd = self._cfg.fiducial_noise_std
        std = np.array([sd, sd, sd / max(self._radius, 1e-3)])
        truth = np.asarray(pose_true, float).copy()
        if self.D == 2:
            truth[2] = self._initial_pose[2]
            std[2] = 0.0
        est = truth + rng.normal(size=3) * std
        particles = est[: self.D] + rng.normal(size=(self.N, self.D)) * std[: self.D]
        return dc.replace(s, particles=particles, log_w=np.full(self.N, -np.log(self.N)),
                          mean=est, cov=np.diag(std ** 2), step=s.step + 1, ess=float(self.N))

    # ------------------------------------------------------------------ Drake plumbing
    def get_state(self, context) -> PFState:
        return context.get_abstract_state(self._state_idx).get_value()

    def _set(self, state, value: PFState):
        state.get_mutable_abstract_state(self._state_idx).set_value(value)

    def _on_init(self, context, state):
        self._set(state, self.initial_state(0))
        return EventStatus.Succeeded()

    def _on_update(self, context, state):
        s = self.get_state(context)
        duration = None
        if self._sample_time_port.HasValue(context):
            sample_time = float(self._sample_time_port.Eval(context)[0])
            if same_sample(s.sample_time, sample_time, self.period):
                self._set(state, dc.replace(s, repeated_samples=s.repeated_samples + 1))
                return EventStatus.Succeeded()
            elapsed = sample_time - s.sample_time  # NaN before the first, with -inf: no report
            if np.isfinite(elapsed):  # the joints moved over this time (a report may be lost)
                duration = float(np.clip(elapsed, self.period, MAX_REPLAY_PERIODS * self.period))
            s = dc.replace(s, sample_time=sample_time)
        if self.mode == "fiducial":
            self._set(state, self.fiducial_step(s, self._true_port.Eval(context)))
            return EventStatus.Succeeded()
        q6 = self._q_port.Eval(context)
        z = self._z_port.Eval(context)
        disp = None
        if self._disp_port.HasValue(context):
            d2 = np.asarray(self._disp_port.Eval(context), float)
            disp = np.array([d2[0], d2[1], 0.0]) * (self.period / self._control_period)
        self._set(state, self.step(s, q6, z, disp, duration))
        return EventStatus.Succeeded()

    def _calc_pose(self, context, output: BasicVector):
        output.SetFromVector(self.get_state(context).mean)

    def _calc_cov(self, context, output: BasicVector):
        output.SetFromVector(self.get_state(context).cov.reshape(-1))

    def _calc_particles(self, context, output):
        output.set_value(self.get_state(context).particles)

    def _calc_rejected(self, context, output: BasicVector):
        output.SetFromVector([float(self.get_state(context).rejected)])

    def _calc_ess(self, context, output: BasicVector):
        output.SetFromVector([self.get_state(context).ess])

    def _calc_beams_on_object(self, context, output: BasicVector):
        output.SetFromVector([float(self.beams_on_object(self.get_state(context)))])

    def beams_on_object(self, s: PFState) -> int:
        """How many of the eight beams would end on the object if it were at the estimate
        (at the joints of the last update, within the module's no-target distance); -1 before
        the first update and in fiducial mode (no joints)."""
        if self.mode == "fiducial" or not np.all(np.isfinite(s.q_prev)):
            return -1
        view = self._sensor.hand_view(s.q_prev)
        _, (_, on) = self._sensor.expected_readings(s.mean[None, : self.D], view,
                                                    with_object_mask=True)
        return int(np.count_nonzero(on))


def make_estimator(scenario: Scenario, **kwargs) -> ParticleFilterEstimator:
    """The estimator for a scenario, named "estimator" (its inputs are the caller's to connect;
    `drake_hand.experiments.wiring` does it for the trial)."""
    est = ParticleFilterEstimator(scenario, **kwargs)
    est.set_name(ESTIMATOR_NAME)
    return est
