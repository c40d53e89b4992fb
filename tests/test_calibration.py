"""The ToF calibration against the hand (drake_hand/estimation/calibration.py): from a finger
sweep read with no object in the hand, the per-sensor range offsets and the shared cone are
recovered; glitches do not pull the offsets; a nominal sensor gives no correction."""

import numpy as np
import pytest

from drake_hand.estimation.calibration import calibration_joint_angles, fit_tof_calibration
from drake_hand.experiments.bench import GraspData
from drake_hand.experiments.calibration_sweep import OUT_OF_REACH_XY
from drake_hand.scenario import load_scenario

OFFSETS = [2.5, -1.0, 3.0, -2.0, 1.5, -3.0, 0.5, 2.0]  # mm
CONES = (0.0, 2.0, 4.0, 6.0, 8.0)  # a coarse grid, then the fine one about its best


def _sweep(cone_deg, offsets, glitch=0.0, noise=0.5, steps=7, repeats=2):
    model = load_scenario()
    world = load_scenario()
    world.tof.cone_half_angle_deg, world.tof.offset_mm = cone_deg, list(offsets)
    world.tof.noise_std_mm, world.tof.glitch_probability = noise, glitch
    qs = calibration_joint_angles(model, steps=steps)
    data, rng = GraspData(world), np.random.default_rng(3)
    z = np.array([data.readings(q, np.array([*OUT_OF_REACH_XY, 0.0]), rng) for q in qs
                  for _ in range(repeats)])
    return model, np.repeat(qs, repeats, axis=0), z


def test_recovers_offsets_and_cone_despite_glitches():
    model, q, z = _sweep(5.0, OFFSETS, glitch=0.05)
    cal = fit_tof_calibration(model, q, z, cones_deg=CONES)
    assert cal.cone_half_angle_deg == pytest.approx(5.0, abs=0.5)
    np.testing.assert_allclose(cal.offset_mm, OFFSETS, atol=0.6)
    assert min(cal.used) >= 20  # every sensor saw the hand in enough readings
    s = cal.apply(model)
    assert s.estimator.tof_offset_mm == cal.offset_mm and model.estimator.tof_offset_mm == []


def test_nominal_sensor_needs_no_correction():
    model, q, z = _sweep(0.0, [0.0] * 8)
    cal = fit_tof_calibration(model, q, z, cones_deg=CONES)
    assert cal.cone_half_angle_deg <= 0.5
    np.testing.assert_allclose(cal.offset_mm, 0.0, atol=0.4)


def test_bad_shapes_refused():
    model = load_scenario()
    with pytest.raises(ValueError, match="joint_angles"):
        fit_tof_calibration(model, np.zeros((4, 6)), np.zeros((3, 8)))


def test_a_dead_sensor_is_flagged_not_calibrated():
    """A sensor that never reports a target in range gets no offset and is named."""
    model, q, z = _sweep(5.0, OFFSETS)
    z[:, 3] = 255.0
    cal = fit_tof_calibration(model, q, z, cones_deg=CONES)
    assert cal.used[3] == 0 and cal.offset_mm[3] == 0.0
    assert cal.thin_sensors() == [3]
    assert np.allclose(np.delete(cal.offset_mm, 3), np.delete(OFFSETS, 3), atol=0.5)
