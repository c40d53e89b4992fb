"""`drake-hand calibrate`: the ToF calibration sweep run through the station's hand.* ports
(drake_hand/experiments/calibration_sweep.py). On the simulated station and through the whole
emulated hardware path (pseudo-terminal servos and board, the real driver, LCM memq://) it
recovers the drawn sensors' offsets and cone; samples taken while the board is silent are
dropped and counted; its YAML goes back into a scenario and nothing else does."""

import numpy as np
import pytest
from typer.testing import CliRunner

from drake_hand.emulation.faults import Fault
from drake_hand.estimation.calibration import ToFCalibration
from drake_hand.experiments import calibration_sweep as cs
from drake_hand.scenario import ScenarioError, load_scenario, scenario_file, with_calibration

STEPS = 4  # 16 configurations (37 s of sweep) in simulation
# 16 configurations (37 s of wall clock), on seed 6's world (noise 2.3 mm, 0.7 % glitches): a
# real-time sweep samples what the scheduling gives it, and 3 x 3 left some sensor's offset on
# 27 readings, 3-4 mm off in some runs.
EMULATED_STEPS = 4


@pytest.fixture(scope="module")
def realistic():
    return load_scenario(scenario_file("realistic.yaml"))


def test_plan_holds_every_configuration_with_every_brake_engaged(realistic):
    plan = cs.sweep_plan(realistic, STEPS)
    assert len(plan.holds) == STEPS ** 2 == len(plan.joint_angles)
    # Consecutive configurations of the snake move one finger only.
    moved = np.abs(np.diff(plan.joint_angles, axis=0)).reshape(-1, 2, 3).max(axis=2) > 0
    assert np.all(moved.sum(axis=1) == 1)
    for lo, hi in plan.holds:
        k = np.searchsorted(plan.times, lo, side="right") - 1  # the command during the hold
        assert plan.times[k] <= lo and (k + 1 == len(plan.times) or plan.times[k + 1] >= hi)
        assert np.all(plan.brakes[k] == 1)
    assert plan.holds[-1, 1] <= plan.duration
    with pytest.raises(ValueError, match="steps = 1"):
        cs.sweep_plan(realistic, 1)


def _errors(run):
    s = run.summary()
    return s["offset_error_mm_rms"], s["offset_error_mm_max"], abs(s["cone_error_deg"])


def test_simulated_sweep_recovers_the_drawn_sensors(realistic):
    run = cs.calibrate_simulated(realistic, seed=3, steps=STEPS)
    truth = run.truth
    assert np.ptp(truth["tof_offset_mm"]) > 3.0 and truth["cone_half_angle_deg"] > 5.0
    rms, worst, cone = _errors(run)
    assert rms < 1.2 and worst < 2.5 and cone < 1.0, run.summary()
    # Uncalibrated, the filter's model would be off by the offsets themselves.
    assert rms < 0.5 * np.sqrt(np.mean(np.square(truth["tof_offset_mm"])))
    # The held samples come from every configuration, near the planned joints (a tendon-driven
    # finger does not reach them exactly; the fit takes the measured ones).
    assert set(run.record.configuration) == set(range(STEPS ** 2))
    assert np.max(np.abs(run.record.joint_angles
                         - run.plan.joint_angles[run.record.configuration])) < 0.15


def test_nominal_sensors_need_no_calibration():
    run = cs.calibrate_simulated(load_scenario(), seed=0, steps=STEPS)
    assert run.truth == {"tof_offset_mm": [0.0] * 8, "cone_half_angle_deg": 0.0}
    rms, worst, cone = _errors(run)
    assert worst < 1.0 and cone < 1.0, run.summary()


def test_emulated_hardware_sweep_drops_what_the_silent_board_did_not_send(realistic, tmp_path):
    """The board goes silent for 1.5 s during the third configuration's hold: the interface
    holds the hand, and the samples of that time are dropped and counted, not fitted; no board
    report is fitted twice."""
    third = cs.sweep_plan(realistic, EMULATED_STEPS).holds[2]
    fault = Fault("board", "silent", 1.5, float(third[0]) - 0.5)
    run = cs.calibrate_emulated(realistic, tmp_path / "dev", seed=6, steps=EMULATED_STEPS,
                                faults=[fault], echo=lambda *_: None)
    assert run.record.stale_samples > 0
    assert 2 not in set(run.record.configuration)
    # Statuses are not in step with the board's reports, so a sample can carry the report of
    # the sample before (27 of 135 in one run here): those are dropped and counted, and each
    # report is fitted once.
    gaps = np.diff(run.record.report_time)
    assert np.all(np.abs(gaps) > 0.25 / realistic.tof.rate_hz), np.sort(np.abs(gaps))[:5]
    rms, worst, cone = _errors(run)
    assert rms < 1.5 and worst < 3.0 and cone < 1.5, run.summary()


def test_the_written_calibration_is_what_a_scenario_takes(tmp_path):
    cal = ToFCalibration([2.504, -1.0, 3.0, -2.0, 1.5, -3.0, 0.5, 2.0], 6.25, [9] * 8, {})
    path = tmp_path / "cal.yaml"
    path.write_text(cs.calibration_yaml(cal, "a header\nof two lines"))
    s = with_calibration(load_scenario(), path)
    assert s.estimator.tof_offset_mm == pytest.approx(cal.offset_mm, abs=0.005)
    assert s.estimator.cone_half_angle_deg == pytest.approx(cal.cone_half_angle_deg, abs=0.005)
    other = tmp_path / "other.yaml"
    other.write_text("estimator:\n  num_particles: 10\n")
    with pytest.raises(ScenarioError, match="num_particles"):
        with_calibration(load_scenario(), other)
    swept = load_scenario()
    swept.estimator.calibration = "sweep"
    with pytest.raises(ScenarioError, match="estimator.calibration = 'sweep'"):
        with_calibration(swept, path)
    with pytest.raises(ScenarioError, match="not found"):
        with_calibration(load_scenario(), tmp_path / "missing.yaml")


@pytest.mark.parametrize("args, message", [
    (["--steps", "1"], "--steps = 1"),
    (["--fault", "board:silent"], "--fault needs --hardware --emulated"),
    (["--emulated"], "--emulated needs --hardware"),
    (["--hardware", "--emulated", "--fault", "board:melt"], "board:melt"),
])
def test_calibrate_refuses_bad_options_in_one_line(args, message):
    from drake_hand.cli import app

    r = CliRunner().invoke(app, ["calibrate", *args])
    assert r.exit_code == 2, r.output
    assert message in r.output and len(r.output.strip().splitlines()) == 1


def test_hardware_sweep_needs_a_driver():
    from pydrake.lcm import DrakeLcm

    from drake_hand.hardware.config import HardwareConfig

    with pytest.raises(RuntimeError, match="is `drake-hand driver` running"):
        cs.calibrate_hardware(load_scenario(), DrakeLcm("memq://"),
                              HardwareConfig(lcm_url="memq://"), steps=2)
