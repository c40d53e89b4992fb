"""Hardware driver configuration (``diagrams/hardware_config.yaml``).

Load with ``load_hardware_config(filename)`` (uses ``pydrake.common.yaml.yaml_load_typed``; unknown
keys raise) and check with ``HardwareConfig.validate()``, which raises ``ConfigError`` naming the
field and the value. Orderings follow docs/architecture.md (joints/brakes left_j0..right_j2,
motors left, right).
"""



import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

AMP_PER_CURRENT_UNIT = 2.69e-3  # XM430-W350 Current Limit / Present Current unit, A
VALID_BAUD_RATES = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3, 2_000_000: 4, 3_000_000: 5,
                    4_000_000: 6, 4_500_000: 7}


def default_config_path() -> Path:
    """The shipped diagrams/hardware_config.yaml (package drake_hand.scenarios)."""
    from importlib.resources import files

    return Path(str(files("drake_hand.scenarios") / "hardware_config.yaml"))


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field and the value."""


@dataclass
class HardwareConfig:
    """Everything the hardware driver needs.

    Units: rad, s, A, Hz. Encoder zero offsets are raw 12-bit counts at joint angle 0; joint angle
    = direction * (counts - zero) * 2 pi / 4096, wrapped to (-pi, pi].
    """

    # Dynamixel bus
    dynamixel_port: str = "/dev/ttyUSB0"
    baud_rate: int = 57600
    servo_ids: list[int] = field(default_factory=lambda: [1, 2])  # left, right
    current_limit: int = 600  # raw units of 2.69 mA (600 = 1.61 A); 0..1193
    position_p_gain: int = 800  # raw Position P Gain (P = value / 128)
    motor_directions: list[int] = field(default_factory=lambda: [1, 1])  # +1/-1, winding = +
    motor_zero_offsets: list[float] = field(default_factory=lambda: [0.0, 0.0])  # rad at servo 0
    motor_lower_limits: list[float] = field(default_factory=lambda: [0.0, 0.0])  # rad
    motor_upper_limits: list[float] = field(default_factory=lambda: [12.0, 12.0])  # rad
    servo_timeout_ms: float = 34.0  # reply timeout, ms (SDK default 2 x 16 ms USB latency + 2)

    # Board
    board_port: str = "/dev/ttyACM0"
    board_baud: int = 115200
    encoder_zero_offsets: list[int] = field(default_factory=lambda: [0] * 6)  # counts
    encoder_directions: list[int] = field(default_factory=lambda: [1] * 6)  # +1/-1
    joint_lower_limits: list[float] = field(default_factory=lambda: [0.0] * 6)  # rad
    joint_upper_limits: list[float] = field(default_factory=lambda: [math.pi / 2] * 6)  # rad
    board_stale_timeout: float = 0.2  # s without a valid report => board not fresh
    board_reconnect_min: float = 0.1  # s, first back-off after the port vanished
    board_reconnect_max: float = 2.0  # s, back-off cap

    # Safety
    command_timeout: float = 0.5  # s without a command => safe state
    safe_brakes: list[int] = field(default_factory=lambda: [1] * 6)  # 1 = engaged

    # LCM
    lcm_url: str = ""  # "" = LCM default (LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0)
    status_channel: str = "HAND_STATUS"
    command_channel: str = "HAND_COMMAND"
    status_rate: float = 30.0  # Hz
    # Hardware interface (drake_hand.station.hardware_interface): a status older than this is stale, s;
    # while stale the interface holds the motors at their last measured positions, brakes on.
    status_max_age: float = 0.2

    @property
    def current_limit_amps(self) -> float:
        """Current limit in A."""
        return self.current_limit * AMP_PER_CURRENT_UNIT

    def validate(self) -> "HardwareConfig":
        """Raise ConfigError naming the first bad field and its value; returns self."""

        def bad(name, value, why):
            raise ConfigError(f"hardware config: {name} = {value!r}: {why}")

        def vec(name, n):
            v = getattr(self, name)
            if len(v) != n:
                bad(name, v, f"needs {n} values, has {len(v)}")
            return v

        for name in ("dynamixel_port", "board_port", "status_channel", "command_channel"):
            if not getattr(self, name):
                bad(name, getattr(self, name), "must not be empty")
        if self.status_channel == self.command_channel:
            bad("command_channel", self.command_channel, "must differ from status_channel")
        if self.baud_rate not in VALID_BAUD_RATES:
            bad("baud_rate", self.baud_rate, f"not a Dynamixel baud rate {sorted(VALID_BAUD_RATES)}")
        if self.board_baud <= 0:
            bad("board_baud", self.board_baud, "must be positive")
        ids = vec("servo_ids", 2)
        if len(set(ids)) != 2 or not all(0 <= i <= 252 for i in ids):
            bad("servo_ids", ids, "must be two distinct IDs in 0..252")
        if not 0 < self.current_limit <= 1193:
            bad("current_limit", self.current_limit, "must be in 1..1193 (units of 2.69 mA)")
        if not 0 <= self.position_p_gain <= 16383:
            bad("position_p_gain", self.position_p_gain, "must be in 0..16383")
        for name, n in (("motor_directions", 2), ("encoder_directions", 6)):
            if any(d not in (1, -1) for d in vec(name, n)):
                bad(name, getattr(self, name), "each must be +1 or -1")
        vec("motor_zero_offsets", 2)
        if any(not 0 <= c < 4096 for c in vec("encoder_zero_offsets", 6)):
            bad("encoder_zero_offsets", self.encoder_zero_offsets, "each must be in 0..4095")
        for lo_name, hi_name, n, bound in (
                ("motor_lower_limits", "motor_upper_limits", 2, 256 * 2 * math.pi),
                ("joint_lower_limits", "joint_upper_limits", 6, math.pi)):
            lo, hi = vec(lo_name, n), vec(hi_name, n)
            for i in range(n):
                if not math.isfinite(lo[i]) or abs(lo[i]) > bound:
                    bad(f"{lo_name}[{i}]", lo[i], f"must be finite and within +-{bound:.4g}")
                if not math.isfinite(hi[i]) or abs(hi[i]) > bound:
                    bad(f"{hi_name}[{i}]", hi[i], f"must be finite and within +-{bound:.4g}")
                if lo[i] >= hi[i]:
                    bad(f"{lo_name}[{i}]", lo[i], f"must be below {hi_name}[{i}] = {hi[i]}")
        if any(b not in (0, 1) for b in vec("safe_brakes", 6)):
            bad("safe_brakes", self.safe_brakes, "each must be 0 or 1")
        for name in ("command_timeout", "status_rate", "status_max_age", "board_stale_timeout",
                     "servo_timeout_ms", "board_reconnect_min", "board_reconnect_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                bad(name, v, "must be a positive number")
        if self.board_reconnect_max < self.board_reconnect_min:
            bad("board_reconnect_max", self.board_reconnect_max,
                f"must be >= board_reconnect_min = {self.board_reconnect_min}")
        return self

    def replace(self, **changes) -> "HardwareConfig":
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes).validate()


def load_hardware_config(filename: str | Path | None = None) -> HardwareConfig:
    """Load and validate a HardwareConfig YAML (default: diagrams/hardware_config.yaml).

    Raises ConfigError (one line, naming the field) on unknown keys, wrong types or bad values.
    """
    from pydrake.common.yaml import yaml_load_typed

    path = Path(filename) if filename is not None else default_config_path()
    if not path.is_file():
        raise ConfigError(f"hardware config: file {str(path)!r} not found")
    try:
        cfg = yaml_load_typed(schema=HardwareConfig, filename=str(path),
                              defaults=HardwareConfig())
    except Exception as e:  # yaml_load_typed raises RuntimeError/TypeError/ValueError/...
        raise ConfigError(f"hardware config {path.name}: {_explain(path, e)}") from None
    return cfg.validate()


def _explain(path: Path, error: Exception) -> str:
    """One line naming the offending field: re-load the keys one at a time to find it."""
    from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

    msg = " ".join(str(error).split())
    try:
        raw = yaml_load(filename=str(path))
    except Exception:
        return msg
    if not isinstance(raw, dict):
        return f"expected a mapping of fields, got {raw!r}"
    for key, value in raw.items():
        try:
            yaml_load_typed(schema=HardwareConfig, data=yaml_dump({key: value}),
                            defaults=HardwareConfig())
        except Exception as e:
            return f"{key} = {value!r}: {' '.join(str(e).split())}"
    return msg
