"""A per-sensor ToF calibration against the hand's own geometry: the range offset of each of the
8 sensors and the cone half-angle they share, fitted from readings taken with no object in the
hand, at known joint angles, where the beams end on the palm plate, the other finger or the
table (docs/realistic_world.md, "A calibration against the hand").

The fit is what the filter's sensor model (`BeamSensorModel`) predicts for those readings: for
each cone half-angle of a grid, the expected distances at every sample; each sensor's offset is
the median residual (robust to glitches); the cone is the one whose residuals, after the
offsets, are smallest (a Huber loss). Only readings with a target inside the device's range on
both sides are used (no minimum-range or no-target clamping). The result goes into
`estimator.tof_offset_mm` and `estimator.cone_half_angle_deg`.

The fit also says when the hand does not move as its model says: with several readings per
configuration, each sensor's residuals are split into their spread within a configuration
(the sensor's noise) and the spread of the configurations' means (what an offset and a cone do
not explain: an encoder zero that is off, a link or a mount that differs from the model), the
lack-of-fit F statistic of a regression with replicates. F near 1 is noise; a sensor above
`LACK_OF_FIT_F` is named (`misfit_sensors`), its offset fitted to readings the model does not
explain.
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np
from scipy import stats

from drake_hand.estimation.sensor_model import BeamSensorModel
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import Scenario
from drake_hand.sensing.tof_system import NUM_BEAMS

__all__ = ["ToFCalibration", "calibration_joint_angles", "fit_tof_calibration", "lack_of_fit"]

CONE_GRID_DEG = tuple(float(a) for a in np.arange(0.0, 12.5, 1.0))  # the coarse grid
FINE_STEP_DEG = 0.25  # then +-3 steps of this about the coarse grid's best
HUBER_MM = 3.0  # residuals beyond this count linearly (glitches, stray returns)
MARGIN_MM = 5.0  # a reading within this of the range's ends is not used
MIN_READINGS = 20  # a sensor whose offset rests on fewer usable readings is flagged
# Lack-of-fit F above which a sensor is named. Chosen on the realistic world's tuning draws
# (seeds 0-9, kinematic sweep): every sensor of every draw at most 2.0 with the joints read
# exactly; with encoder zero errors in [-1, 1] deg, 6 of 10 draws above 3, the six whose fitted
# offsets were 1.6-5.2 mm wrong (the other four at most 1.8; docs/analysis/
# calibration_lack_of_fit.py, docs/realistic_world.md, "Encoder zero errors").
LACK_OF_FIT_F = 3.0
READING_QUANTUM_MM = 1.0  # the VL6180X reports whole millimetres
GLITCH_SIGMAS = 4.0  # residuals beyond this many robust sigmas (and 3 mm) are not in the test


@dc.dataclass
class ToFCalibration:
    """Fitted per-sensor offsets (mm, 8) and the shared cone half-angle (deg); `used` (8,) the
    readings each sensor's offset rests on (a sensor with none keeps offset 0: not
    calibrated); `cost` the Huber cost per cone of the grid."""

    offset_mm: list
    cone_half_angle_deg: float
    used: list
    cost: dict
    # Per sensor: the lack-of-fit F statistic and its p-value (None without replicates).
    lack_of_fit_f: list = dc.field(default_factory=lambda: [None] * NUM_BEAMS)
    lack_of_fit_p: list = dc.field(default_factory=lambda: [None] * NUM_BEAMS)

    def thin_sensors(self, minimum: int = MIN_READINGS) -> list[int]:
        """Sensors (0-based) whose offset rests on fewer than `minimum` usable readings: a dead
        sensor, or a beam that saw nothing within range during the sweep."""
        return [j for j, n in enumerate(self.used) if n < minimum]

    def misfit_sensors(self, threshold: float = LACK_OF_FIT_F) -> list[int]:
        """Sensors (0-based) whose readings vary between configurations more than their noise
        and the fitted offset and cone explain (lack-of-fit F above `threshold`)."""
        return [j for j, f in enumerate(self.lack_of_fit_f) if f is not None and f > threshold]

    def misfit_warning(self, threshold: float = LACK_OF_FIT_F) -> str | None:
        """The one sentence that names the `misfit_sensors` (1-based) and their F, and what to
        check; None when no sensor is named."""
        bad = self.misfit_sensors(threshold)
        if not bad:
            return None
        return (f"the readings of sensor(s) {', '.join(str(j + 1) for j in bad)} vary between "
                f"configurations more than their noise and an offset explain (lack-of-fit F "
                f"{', '.join(f'{self.lack_of_fit_f[j]:.1f}' for j in bad)}, above "
                f"{threshold:g}): the hand does not move as its model says; check the encoder "
                f"zeros before using the offsets")

    def apply(self, scenario: Scenario) -> Scenario:
        """A copy of `scenario` whose filter uses this calibration."""
        s = copy.deepcopy(scenario)
        s.estimator.tof_offset_mm = [float(v) for v in self.offset_mm]
        s.estimator.cone_half_angle_deg = float(self.cone_half_angle_deg)
        return s


def calibration_joint_angles(scenario: Scenario, steps: int = 13) -> np.ndarray:
    """(steps**2, 6) joint angles of a calibration sweep: each finger independently from open
    to 1.2x its preset grasp, along the grasp's direction (the path the approach takes)."""
    q_grasp = preset_grasp(scenario)
    a = np.linspace(0.0, 1.2, steps)
    left, right = q_grasp[:3], q_grasp[3:]
    return np.array([np.concatenate([u * left, v * right]) for u in a for v in a])


def fit_tof_calibration(scenario: Scenario, joint_angles, readings_mm,
                        cones_deg=CONE_GRID_DEG) -> ToFCalibration:
    """Fits the calibration from `readings_mm` (K, 8) taken at `joint_angles` (K, 6) with no
    object in the hand (several readings per configuration may repeat its joint angles)."""
    q = np.asarray(joint_angles, float)
    z = np.asarray(readings_mm, float)
    if q.shape[0] != z.shape[0] or q.shape[1:] != (6,) or z.shape[1:] != (8,):
        raise ValueError(f"joint_angles {q.shape} and readings_mm {z.shape} must be (K, 6) "
                         f"and (K, 8)")
    tof = scenario.tof
    lo, hi = tof.min_range_mm + MARGIN_MM, min(tof.no_target_beyond_mm, tof.max_range_mm) - MARGIN_MM
    unique, inverse = np.unique(q, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    model = BeamSensorModel(scenario, 2, 0.0, 0.0, scenario.estimator.cone_rays)
    views = [model.hand_view(qk) for qk in unique]

    def fit_at(cone: float):
        """(mean Huber cost, offsets (8,), readings used (8,), residuals (K, 8), usable
        (K, 8)) with the cone `cone` (deg)."""
        t = np.array([model.hand_hits(v, cone) for v in views])[inverse] * 1000.0
        ok = (z > lo) & (z < hi) & (t > lo) & (t < hi)
        r = np.where(ok, z - t, np.nan)
        offset = np.array([np.median(r[ok[:, j], j]) if ok[:, j].any() else 0.0
                           for j in range(NUM_BEAMS)])
        e = np.abs(r - offset)[ok]
        cost = np.sum(np.where(e <= HUBER_MM, 0.5 * e ** 2, HUBER_MM * (e - 0.5 * HUBER_MM)))
        return float(cost) / max(1, e.size), offset, ok.sum(axis=0), r - offset, ok

    fits = {float(c): fit_at(float(c)) for c in cones_deg}
    # Then a finer grid about the best cone of the coarse one.
    coarse = min(fits, key=lambda c: fits[c][0])
    for c in coarse + FINE_STEP_DEG * np.arange(-3, 4):
        if c >= 0.0 and float(c) not in fits:
            fits[float(c)] = fit_at(float(c))
    cone = min(fits, key=lambda c: fits[c][0])
    _, offset, used, residual, ok = fits[cone]
    tests = [lack_of_fit(residual[ok[:, j], j], inverse[ok[:, j]]) for j in range(NUM_BEAMS)]
    return ToFCalibration([float(v) for v in offset], cone, [int(n) for n in used],
                          {c: f[0] for c, f in sorted(fits.items())},
                          [f for f, _ in tests], [p for _, p in tests])


def lack_of_fit(residual, configuration, quantum: float = READING_QUANTUM_MM,
                ) -> tuple[float | None, float | None]:
    """(F, p) of the lack-of-fit test for one sensor's residuals [mm] (after its offset),
    grouped by `configuration` (an index per reading): the mean square of the configurations'
    mean residuals about the overall mean (C - 1 degrees of freedom) over the mean square within
    configurations (N - C). Readings come in steps of `quantum` (mm): where the noise is small
    against it, each configuration's rounding is a bias of variance up to quantum^2 / 12 that
    its replicates share, so the denominator gets n * quantum^2 / 12 (n the mean replicates)
    added, which keeps F near 1 for a hand that fits. Glitches (beyond GLITCH_SIGMAS robust
    sigmas and 3 mm of the median) and configurations with one reading are left out. (None,
    None) without two configurations that have replicates."""
    r = np.asarray(residual, float)
    c = np.asarray(configuration)
    if r.size:
        med = np.median(r)
        sigma = 1.4826 * np.median(np.abs(r - med))
        keep = np.abs(r - med) <= max(GLITCH_SIGMAS * sigma, HUBER_MM)
        r, c = r[keep], c[keep]
    _, group, count = np.unique(c, return_inverse=True, return_counts=True)
    replicated = count[group] >= 2
    r, group = r[replicated], group.reshape(-1)[replicated]
    _, group, count = np.unique(group, return_inverse=True, return_counts=True)
    n_groups, n = len(count), len(r)
    if n_groups < 2 or n <= n_groups:
        return None, None
    means = np.bincount(group, r) / count
    within = float(np.sum((r - means[group]) ** 2)) / (n - n_groups)
    within += float(np.mean(count)) * quantum ** 2 / 12.0
    between = float(np.sum(count * (means - r.mean()) ** 2)) / (n_groups - 1)
    if within <= 0.0:
        return None, None
    f = between / within
    return float(f), float(stats.f.sf(f, n_groups - 1, n - n_groups))

