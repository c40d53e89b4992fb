"""The hardware's configuration: the servos (`ServoConfig`, the scenario's `servo` section, read
by the simulation and the driver alike) and the driver's devices (`HardwareConfig`,
``diagrams/hardware_config.yaml``).

Both are plain dataclasses; `validate()` raises `ConfigError` naming the field and the value.
YAML loading (``yaml_load_typed``) lives in `drake_hand.scenario` (this package imports no
pydrake). Orderings follow docs/architecture.md (joints/brakes left_j0..right_j2, motors left,
right).
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from drake_hand.hardware import xm430


def default_config_path() -> Path:
    """The shipped diagrams/hardware_config.yaml (package drake_hand.scenarios)."""
    from importlib.resources import files

    return Path(str(files("drake_hand.scenarios") / "hardware_config.yaml"))


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field and the value."""


def _finite(name: str, value, lo: float = -math.inf, lo_open: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < lo or (lo_open and value == lo):
        what = "a finite number" if lo == -math.inf else (
            f"a finite number {'>' if lo_open else '>='} {lo:g}")
        raise ConfigError(f"{name} = {value!r}: must be {what}")


@dataclass
class ServoConfig:
    """The two Dynamixel XM430-W350-R servos in current-based position mode (operating mode 5),
    as the simulation models them and the driver configures them. Motor angles in rad of the
    motor shaft (winding = positive); currents in A.
    """

    # Current limit (A): with the torque constant, the tendon tension limit. 0.3 A: 0.4 N m at
    # the spool, 40 N of tendon, about 2.5 N at a pad (docs/hand_design.md). The driver writes
    # current_limit * current_boost_max to the Current Limit register and current_limit times
    # the commanded factor (1 unless a push boost asks more) to Goal Current.
    current_limit: float = 0.3
    # The most a push-force factor (the station's `hand.motor_current_factor` input,
    # controller.push_boost) may raise the current to, as a multiple of `current_limit`; the
    # simulated spools' effort limit is current_limit * this. 1 = no raise.
    current_boost_max: float = 1.0
    torque_constant: float = 1.33  # N m / A (4.1 N m stall at ~3.1 A)
    # Position loop of the servo, as an implicit PD on the spool: N m/rad, N m s/rad.
    kp: float = 4.0
    kd: float = 0.05
    # Motor position limits (rad): the station clamps goals to them, the controller samples
    # within them and the driver clamps commands to them (and reports the clamp).
    position_limits: list[float] = field(default_factory=lambda: [-0.5, 12.0])
    # Profile velocity (rad/s of the motor shaft; 0 = unlimited): the servo's trajectory
    # generator moves the goal no faster than this (register 112, unit 0.229 rpm).
    profile_velocity: float = 0.5
    counts_per_revolution: int = xm430.COUNTS_PER_REV

    @property
    def current_limit_units(self) -> int:
        """The Current Limit register value (units of 2.69 mA): current_limit times
        current_boost_max, the most any Goal Current may ask."""
        return self.goal_current_units(self.current_boost_max)

    def goal_current_units(self, factor: float) -> int:
        """The Goal Current register value for `factor` times `current_limit`."""
        return max(1, min(xm430.CURRENT_LIMIT_MAX,
                          round(factor * self.current_limit / xm430.AMP_PER_CURRENT_UNIT)))

    def validate(self, prefix: str = "servo") -> "ServoConfig":
        """Raise ConfigError naming the first bad field (as `{prefix}.field`); returns self."""
        amps_max = xm430.CURRENT_LIMIT_MAX * xm430.AMP_PER_CURRENT_UNIT
        _finite(f"{prefix}.current_limit", self.current_limit, 0.0, lo_open=True)
        if self.current_limit > amps_max:
            raise ConfigError(f"{prefix}.current_limit = {self.current_limit!r}: must be at "
                              f"most {amps_max:.2f} A (the XM430's Current Limit)")
        _finite(f"{prefix}.current_boost_max", self.current_boost_max, 1.0)
        if self.current_limit * self.current_boost_max > amps_max:
            raise ConfigError(f"{prefix}.current_boost_max = {self.current_boost_max!r}: "
                              f"current_limit times it must be at most {amps_max:.2f} A")
        _finite(f"{prefix}.torque_constant", self.torque_constant, 0.0, lo_open=True)
        _finite(f"{prefix}.kp", self.kp, 0.0, lo_open=True)
        _finite(f"{prefix}.kd", self.kd, 0.0)
        _finite(f"{prefix}.profile_velocity", self.profile_velocity, 0.0)
        lim = self.position_limits
        if not isinstance(lim, list) or len(lim) != 2:
            raise ConfigError(f"{prefix}.position_limits = {lim!r}: must be [lower, upper]")
        bound = xm430.MULTI_TURN_LIMIT * xm430.RAD_PER_COUNT
        for i, v in enumerate(lim):
            _finite(f"{prefix}.position_limits[{i}]", v)
            if abs(v) > bound:
                raise ConfigError(f"{prefix}.position_limits[{i}] = {v!r}: must be within "
                                  f"+-{bound:.4g} rad (the XM430's multi-turn range)")
        if lim[0] >= lim[1]:
            raise ConfigError(f"{prefix}.position_limits = {lim!r}: must be increasing")
        if self.counts_per_revolution < 1:
            raise ConfigError(f"{prefix}.counts_per_revolution = "
                              f"{self.counts_per_revolution!r}: must be >= 1")
        return self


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
    position_p_gain: int = 800  # raw Position P Gain (P = value / 128)
    motor_directions: list[int] = field(default_factory=lambda: [1, 1])  # +1/-1, winding = +
    motor_zero_offsets: list[float] = field(default_factory=lambda: [0.0, 0.0])  # rad at servo 0
    servo_timeout_ms: float = 34.0  # reply timeout, ms (SDK default 2 x 16 ms USB latency + 2)
    servo_stale_timeout: float = 0.1  # s without an accepted reply => servo not fresh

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
        if self.baud_rate not in xm430.BAUD_RATES:
            bad("baud_rate", self.baud_rate, f"not a Dynamixel baud rate {sorted(xm430.BAUD_RATES)}")
        if self.board_baud <= 0:
            bad("board_baud", self.board_baud, "must be positive")
        ids = vec("servo_ids", 2)
        if len(set(ids)) != 2 or not all(0 <= i <= 252 for i in ids):
            bad("servo_ids", ids, "must be two distinct IDs in 0..252")
        if not 0 <= self.position_p_gain <= xm430.POSITION_P_GAIN_MAX:
            bad("position_p_gain", self.position_p_gain,
                f"must be in 0..{xm430.POSITION_P_GAIN_MAX}")
        for name, n in (("motor_directions", 2), ("encoder_directions", 6)):
            if any(d not in (1, -1) for d in vec(name, n)):
                bad(name, getattr(self, name), "each must be +1 or -1")
        for i, v in enumerate(vec("motor_zero_offsets", 2)):
            _finite(f"hardware config: motor_zero_offsets[{i}]", v)
        if any(not 0 <= c < 4096 for c in vec("encoder_zero_offsets", 6)):
            bad("encoder_zero_offsets", self.encoder_zero_offsets, "each must be in 0..4095")
        for lo_name, hi_name, n, bound in (("joint_lower_limits", "joint_upper_limits", 6, math.pi),):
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
                     "servo_timeout_ms", "servo_stale_timeout", "board_reconnect_min", "board_reconnect_max"):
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
