"""The ToF calibration against the hand (drake_hand/estimation/calibration.py): from a finger
sweep read with no object in the hand, the per-sensor range offsets and the shared cone are
recovered; glitches do not pull the offsets; a nominal sensor gives no correction."""

import numpy as np
import pytest

from drake_hand.estimation.calibration import (LACK_OF_FIT_F, calibration_joint_angles,
                                               fit_tof_calibration, lack_of_fit)
from drake_hand.experiments.bench import GraspData
from drake_hand.experiments.calibration_sweep import OUT_OF_REACH_XY
from drake_hand.scenario import load_scenario

OFFSETS = [2.5, -1.0, 3.0, -2.0, 1.5, -3.0, 0.5, 2.0]  # mm
CONES = (0.0, 2.0, 4.0, 6.0, 8.0)  # a coarse grid, then the fine one about its best


def _sweep(cone_deg, offsets, glitch=0.0, noise=0.5, steps=7, repeats=2, joint_error_deg=None):
    """(model, joint angles as read, readings) of a kinematic sweep; `joint_error_deg` (6,):
    the encoders read each joint off by this much."""
    model = load_scenario()
    world = load_scenario()
    world.tof.cone_half_angle_deg, world.tof.offset_mm = cone_deg, list(offsets)
    world.tof.noise_std_mm, world.tof.glitch_probability = noise, glitch
    qs = calibration_joint_angles(model, steps=steps)
    data, rng = GraspData(world), np.random.default_rng(3)
    z = np.array([data.readings(q, np.array([*OUT_OF_REACH_XY, 0.0]), rng) for q in qs
                  for _ in range(repeats)])
    read = qs + (np.deg2rad(joint_error_deg) if joint_error_deg is not None else 0.0)
    return model, np.repeat(read, repeats, axis=0), z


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


def test_lack_of_fit_closed_form():
    """Two configurations read twice: means 2 and 6 about 4, spread 1 within each: F = (2 * 4
    + 2 * 4) / 1 over 4 / 2 = 8 on (1, 2) degrees of freedom."""
    f, p = lack_of_fit([1.0, 3.0, 5.0, 7.0], [0, 0, 1, 1], quantum=0.0)
    assert f == pytest.approx(8.0) and p == pytest.approx(1.0 - np.sqrt(0.8))  # t_2 = sqrt(8)
    assert lack_of_fit([1.0, 3.0, 5.0, 7.0], [0, 0, 1, 1])[0] == pytest.approx(16 / (2 + 2 / 12))
    assert lack_of_fit([1.0, 2.0, 3.0], [0, 1, 2]) == (None, None)  # no replicates
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(50), 3)
    noise = rng.normal(0.0, 2.0, groups.size)
    assert lack_of_fit(noise, groups)[0] < 2.0  # noise alone: F near 1
    biased = noise + rng.normal(0.0, 3.0, 50)[groups]  # a bias per configuration
    f, p = lack_of_fit(biased, groups)
    assert f > LACK_OF_FIT_F and p < 1e-6


def test_encoder_zero_errors_are_named_not_hidden():
    """Joints read 1-1.5 degrees off: the fitted offsets go wrong (they absorb what the joints
    do) and the lack-of-fit test names the sensors; read exactly, no sensor is named."""
    model, q, z = _sweep(5.0, OFFSETS)
    clean = fit_tof_calibration(model, q, z, cones_deg=CONES)
    assert clean.misfit_sensors() == []
    model, q, z = _sweep(5.0, OFFSETS, joint_error_deg=[1.5, -1.0, 1.0, -1.5, 1.0, -1.0])
    off = fit_tof_calibration(model, q, z, cones_deg=CONES)
    assert np.max(np.abs(np.asarray(off.offset_mm) - OFFSETS)) > 1.5
    assert len(off.misfit_sensors()) >= 2, off.lack_of_fit_f
    # One sentence names them (1-based) with their F, in the CLI, the trial log and the YAML.
    assert clean.misfit_warning() is None
    warning = off.misfit_warning()
    assert f"sensor(s) {off.misfit_sensors()[0] + 1}," in warning and "encoder zeros" in warning
    assert f"{off.lack_of_fit_f[off.misfit_sensors()[0]]:.1f}" in warning
    from drake_hand.experiments.calibration_sweep import calibration_yaml

    yaml_text = calibration_yaml(off)
    assert "lack-of-fit" in yaml_text and "encoder" in yaml_text
    assert all(line.startswith("#") for line in yaml_text.splitlines()
               if "lack-of-fit" in line)
    assert "lack-of-fit" not in calibration_yaml(clean)
