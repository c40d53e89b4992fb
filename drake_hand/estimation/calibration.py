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
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np

from drake_hand.estimation.sensor_model import BeamSensorModel
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import Scenario

__all__ = ["ToFCalibration", "calibration_joint_angles", "fit_tof_calibration"]

CONE_GRID_DEG = tuple(float(a) for a in np.arange(0.0, 12.5, 1.0))  # the coarse grid
FINE_STEP_DEG = 0.25  # then +-3 steps of this about the coarse grid's best
HUBER_MM = 3.0  # residuals beyond this count linearly (glitches, stray returns)
MARGIN_MM = 5.0  # a reading within this of the range's ends is not used
MIN_READINGS = 20  # a sensor whose offset rests on fewer usable readings is flagged


@dc.dataclass
class ToFCalibration:
    """Fitted per-sensor offsets (mm, 8) and the shared cone half-angle (deg); `used` (8,) the
    readings each sensor's offset rests on (a sensor with none keeps offset 0: not
    calibrated); `cost` the Huber cost per cone of the grid."""

    offset_mm: list
    cone_half_angle_deg: float
    used: list
    cost: dict

    def thin_sensors(self, minimum: int = MIN_READINGS) -> list[int]:
        """Sensors (0-based) whose offset rests on fewer than `minimum` usable readings: a dead
        sensor, or a beam that saw nothing within range during the sweep."""
        return [j for j, n in enumerate(self.used) if n < minimum]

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
        """(mean Huber cost, offsets (8,), readings used (8,)) with the cone `cone` (deg)."""
        t = np.array([model.hand_hits(v, cone) for v in views])[inverse] * 1000.0
        ok = (z > lo) & (z < hi) & (t > lo) & (t < hi)
        r = np.where(ok, z - t, np.nan)
        offset = np.array([np.median(r[ok[:, j], j]) if ok[:, j].any() else 0.0
                           for j in range(8)])
        e = np.abs(r - offset)[ok]
        cost = np.sum(np.where(e <= HUBER_MM, 0.5 * e ** 2, HUBER_MM * (e - 0.5 * HUBER_MM)))
        return float(cost) / max(1, e.size), offset, ok.sum(axis=0)

    fits = {float(c): fit_at(float(c)) for c in cones_deg}
    # Then a finer grid about the best cone of the coarse one.
    coarse = min(fits, key=lambda c: fits[c][0])
    for c in coarse + FINE_STEP_DEG * np.arange(-3, 4):
        if c >= 0.0 and float(c) not in fits:
            fits[float(c)] = fit_at(float(c))
    cone = min(fits, key=lambda c: fits[c][0])
    _, offset, used = fits[cone]
    return ToFCalibration([float(v) for v in offset], cone, [int(n) for n in used],
                          {c: f[0] for c, f in sorted(fits.items())})

