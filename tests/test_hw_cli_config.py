"""HardwareConfig loading/validation and the `drake-hand driver --check` command."""

import dataclasses
import math

import pytest
from typer.testing import CliRunner

from drake_hand.cli import app
from drake_hand.emulation.emulated_hand import EmulatedHand
from drake_hand.hardware.config import ConfigError, HardwareConfig, ServoConfig
from drake_hand.scenario import load_hardware_config, load_scenario


def test_shipped_config_loads():
    cfg = load_hardware_config()
    assert cfg.servo_ids == [1, 2] and cfg.command_timeout == 0.5 and cfg.status_rate == 30.0
    assert cfg.status_channel == "HAND_STATUS" and cfg.command_channel == "HAND_COMMAND"
    assert cfg.joint_upper_limits == [math.pi / 2] * 6 and cfg.lcm_url == ""


@pytest.mark.parametrize("text, field", [
    ("baud_rate: 12345", "baud_rate = 12345"),
    ("servo_ids: [1]", "servo_ids"),
    ("command_timeout: -1", "command_timeout = -1"),
    ("position_p_gain: abc", "position_p_gain = 'abc'"),
    ("encoder_directions: [1, 1, 1, 1, 1, 0]", "encoder_directions"),
    ("nonsense: 3", "nonsense"),
])
def test_bad_values_name_field_and_value(tmp_path, text, field):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=field.replace("[", r"\[")):
        load_hardware_config(path)


def test_replace_validates():
    with pytest.raises(ConfigError, match=r"motor_zero_offsets\[1\]"):
        HardwareConfig().replace(motor_zero_offsets=[0.0, float("nan")])


@pytest.mark.parametrize("field, value", [
    ("position_limits", [0.0, -1.0]), ("position_limits", [0.0]), ("current_limit", 0.0),
    ("current_limit", 4.0), ("kd", -0.1), ("kp", float("inf")), ("current_boost_max", 0.5),
    ("current_boost_max", 20.0)])
def test_servo_config_names_field_and_value(field, value):
    with pytest.raises(ConfigError, match=rf"servo\.{field}"):
        dataclasses.replace(ServoConfig(), **{field: value}).validate()


def test_driver_and_simulation_share_the_servo_limits():
    """One home: the driver writes the scenario's current limit (A) to the Current Limit
    register and clamps to the scenario's motor position limits."""
    s = load_scenario()
    assert s.servo == ServoConfig()
    assert ServoConfig(current_limit=0.3).current_limit_units == round(0.3 / 2.69e-3)
    boosted = ServoConfig(current_limit=0.3, current_boost_max=2.0)
    assert boosted.current_limit_units == round(0.6 / 2.69e-3)  # the most a Goal Current asks
    assert boosted.goal_current_units(1.0) == round(0.3 / 2.69e-3)


def test_cli_bad_config_is_one_line_no_traceback(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("status_rate: 0")
    r = CliRunner().invoke(app, ["driver", "--config", str(path), "--check"])
    assert r.exit_code == 2
    assert "status_rate = 0" in r.output and "Traceback" not in r.output
    assert len(r.output.strip().splitlines()) == 1


def test_cli_check_finds_emulated_devices(tmp_path):
    with EmulatedHand(tmp_path) as hand:
        r = CliRunner().invoke(app, ["driver", "--dynamixel-port", hand.dynamixel_port,
                                     "--board-port", hand.board_port, "--check"])
        assert r.exit_code == 0, r.output
        assert "servo 1: model 1020" in r.output and "servo 2: model 1020" in r.output
        assert "board: protocol 1" in r.output
        hand.servos.set_silent(2)
        hand.board.close_port()
        r = CliRunner().invoke(app, ["driver", "--dynamixel-port", hand.dynamixel_port,
                                     "--board-port", hand.board_port, "--check"])
        assert r.exit_code == 1, r.output
        assert "servo 2 did not answer" in r.output and "board did not answer" in r.output
