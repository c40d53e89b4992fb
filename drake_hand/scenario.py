"""Typed scenario description, loaded from YAML with `pydrake.common.yaml.yaml_load_typed`.

A scenario holds everything that varies between experiments: the object (shape, size, mass,
initial and goal pose), the plant, the servos, the ToF model, the estimator and the controller.
The hand's dimensions live in `drake_hand/hand/hand_sdf.py` (written to `models/hand.sdf`); the
fingertip's ToF module layout, which a study varies, is the `fingertip` section here. Lengths in metres, angles in radians,
ToF quantities in millimetres (the VL6180X's unit), times in seconds.

Example (see `diagrams/default.yaml`)::

    object:
      shape: !Cylinder {radius: 0.04, height: 0.14}
      initial_xy: [-0.045, 0.045]
"""

import dataclasses as dc
import functools
import math
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

from drake_hand.hardware.config import (ConfigError, HardwareConfig, ServoConfig,
                                        default_config_path)


class ScenarioError(ConfigError):
    """A scenario field has a bad value; the message names the field and the value."""


# ----------------------------------------------------------------------------- object shapes
@dc.dataclass
class Cylinder:
    """Upright cylinder (axis along world z); the paper's object is radius 0.04, height 0.14."""

    radius: float = 0.04
    height: float = 0.14


@dc.dataclass
class Box:
    """Upright box; `size` is the full (x, y, z) extent in the object frame, in metres."""

    size: list[float] = dc.field(default_factory=lambda: [0.07, 0.07, 0.14])


@dc.dataclass
class Sphere:
    radius: float = 0.04


@dc.dataclass
class Capsule:
    """Upright capsule: `radius`, cylindrical `length` between the hemispherical caps."""

    radius: float = 0.04
    length: float = 0.06


ObjectShape = typing.Union[Cylinder, Box, Sphere, Capsule]


@dc.dataclass
class ObjectConfig:
    """The manipulated object, resting on the table (free body; gravity -z)."""

    shape: ObjectShape = dc.field(default_factory=Cylinder)
    mass: float = 0.15
    # Initial position of the object's axis in the table plane and its yaw, W frame.
    initial_xy: list[float] = dc.field(default_factory=lambda: [-0.045, 0.045])
    initial_theta: float = 0.0
    goal_xy: list[float] = dc.field(default_factory=lambda: [0.045, 0.045])
    # Coulomb friction (static = dynamic) of the object-table contact and of the object-pad
    # (fingertip) contact: the coefficient the contact gets. Both sides of each contact (the
    # object's feet and the table; the object's side and the two tip pads) are given this
    # value, because Drake combines two geometries' coefficients as 2ab/(a+b).
    mu_table: float = 0.3
    mu_fingertip: float = 1.2


# ----------------------------------------------------------------------------- physics
@dc.dataclass
class PlantConfig:
    time_step: float = 0.002
    discrete_contact_approximation: str = "sap"
    # How often (s) the runner re-reads `hand.brake_command` and locks/unlocks joints.
    brake_update_period: float = 0.01


@dc.dataclass
class TendonConfig:
    """Tendon routing: the tendon must take up at least what the spool has wound,
    sum_i r_i q_i >= r_spool * theta_motor (slack allowed, never pushes)."""

    moment_arms: list[float] = dc.field(default_factory=lambda: [0.008, 0.008, 0.008])
    spool_radius: float = 0.010
    # Motor angle (rad) at which the tendon becomes taut with the finger straight.
    slack: float = 0.0


@dc.dataclass
class EncoderConfig:
    """AEAT-8800 joint encoders."""

    bits: int = 12
    rate_hz: float = 30.0
    # The simulated joint encoders' zero errors (deg, 6 values in the joints' order left_j0..2,
    # right_j0..2): each reads its joint's true angle plus its value, before quantization.
    # [] = none. On the hand this is a zero offset (hardware config `encoder_zero_offsets`)
    # set a little off; only the simulated station and the emulated board apply it.
    offset_deg: list[float] = dc.field(default_factory=list)


# The largest zero error a scenario may give a joint encoder (deg; encoders.offset_deg,
# world.encoder_offset_deg): beyond it the hand is not zeroed at all.
MAX_ENCODER_OFFSET_DEG = 10.0
# The largest mounting error a scenario may give a ToF sensor (deg; tof.mount_error_deg,
# world.tof_mount_error_deg): beyond it a beam no longer points where its module's design says.
MAX_MOUNT_ERROR_DEG = 20.0
# The largest contact gate (mm; estimator.motion_contact_gate_mm, estimator.still_contact_mm):
# beyond it every particle of a held object counts as touched and the gate does nothing.
MAX_CONTACT_GATE_MM = 50.0


@dc.dataclass
class ToFConfig:
    """VL6180X model. Ranges in mm; noise and glitch figures are estimates (see hardware.md)."""

    rate_hz: float = 30.0
    noise_std_mm: float = 1.5
    glitch_probability: float = 0.005
    min_range_mm: float = 10.0
    max_range_mm: float = 255.0
    # Readings beyond this are reported as no target (the VL6180X's specified absolute range
    # ends near 100 mm; it reports up to 255 mm where it converges).
    no_target_beyond_mm: float = 200.0
    # Conic field of view: 0 = an ideal infinitesimal beam (the paper's sensor model).
    cone_half_angle_deg: float = 0.0
    cone_rays: int = 7
    # `proximity` reports full readings; `tactile` truncates readings above d_tact_max (paper).
    mode: str = "proximity"
    d_tact_max_mm: float = 18.0
    # Per-sensor range offset (mm, 8 entries in the station's beam order, added to the true
    # distance before noise; empty = none): a residual calibration error.
    offset_mm: list[float] = dc.field(default_factory=list)
    # Per-sensor mounting error (deg, 16 entries: for each sensor in the station's beam order
    # a rotation about its frame's x axis, then about its y axis; empty = none): the beam
    # points off the model's direction by about the two angles' root sum of squares.
    mount_error_deg: list[float] = dc.field(default_factory=list)
    seed: int = 0


@dc.dataclass
class FingertipConfig:
    """Where the four ToF modules of each fingertip sit on their arc (radius 15 mm about the
    contact surface's centre, each beam along the arc's radius: the paper's).

    Angles in degrees from the fingertip's palmar normal toward the distal direction. The
    modules point at tilt - 1.5 s, tilt - 0.5 s, tilt + 0.5 s, tilt + 1.5 s (s = spacing).
    The tilt is our estimate (docs/hand_design.md); the spacing is the paper's. The modules
    are frames only (no collision geometry, inside the PDMS cover), so the layout changes what
    the beams see and, through the preset grasp's "object ahead of the module arc", where the
    approach puts the object; not the pads' contact geometry.
    """

    tof_arc_tilt_deg: float = 60.0
    tof_spacing_deg: float = 25.0


# Module directions (deg) that keep every module on the fingertip: off the tip link, which
# leaves the arc centre toward the proximal direction (270 deg; the 20 mm wide link covers
# the 15 mm arc beyond about 228 deg and below about -48 deg).
FINGERTIP_MODULE_RANGE_DEG = (-45.0, 225.0)
# Neighbouring modules at least this far apart (deg): a 4.8 mm long VL6180X on the 15 mm arc.
FINGERTIP_MIN_SPACING_DEG = 18.5


# ----------------------------------------------------------------------------- estimator
@dc.dataclass
class EstimatorConfig:
    """Particle filter (paper section III-C, IV-B)."""

    sensing: str = "proximity"  # proximity | tactile | fiducial
    num_particles: int = 1000
    state: str = "xy"  # xy | xytheta
    initial_std: list[float] = dc.field(default_factory=lambda: [0.005, 0.005, 0.05])
    sigma_mm: float = 5.0
    w1: float = 0.95
    w2: float = 0.05
    z_max_mm: float = 255.0
    d_tact_max_mm: float = 18.0
    motion_noise_std: list[float] = dc.field(default_factory=lambda: [0.0008, 0.0008, 0.01])
    # The motion model's expected displacement (both are the paper's "action executed in a
    # physics simulator"): "replay" re-runs the measured joint motion since the last update in
    # a hand + object plant from the current estimate (estimation/motion_model.py); "controller"
    # takes the MPPI's predicted displacement for its chosen plan, which its coarse rollouts
    # overestimate where friction holds the object (a 4 mm bias in stalls, docs/hand_design.md).
    motion_model: str = "replay"
    # The replay's finger joints follow the measured joint path by an implicit PD of these
    # gains (N m / rad, N m s / rad; effort limit 5 N m): [20, 0.5] lets a finger that pushes
    # the object fall behind the path, so the replay moves the object about half as far as the
    # station does (docs/realistic_world.md, "The motion model's fingers").
    motion_finger_gains: list[float] = dc.field(default_factory=lambda: [20.0, 0.5])
    # Beyond the paper, a mixture that can say "it did not move": at an update that moves the
    # object, a share of the particles stays put (the object held by friction) and the rest
    # takes the displacement. "none" (the paper's): every particle moves; "fixed": a share
    # `stay_share` stays; "adaptive": the share becomes the posterior weight of the particles
    # that stayed (how well "it did not move" explained the readings), within
    # `stay_share_bounds`.
    motion_mixture: str = "none"
    stay_share: float = 0.5
    stay_share_bounds: list[float] = dc.field(default_factory=lambda: [0.1, 0.9])
    # Beyond the paper, "an object that no finger touches does not move" (the table holds it):
    # with a gate > 0 (mm), at an update where the estimate's mean is within the gate of a
    # fingertip pad or finger link, each particle whose footprint is farther than the gate
    # from all of them takes neither the displacement nor the motion noise. Otherwise (the
    # approach, or a mean away from the fingers) every particle moves. 0: every particle
    # always moves (the paper's).
    motion_contact_gate_mm: float = 0.0
    # Beyond the paper, "a hand that did not move did not move the object": at an update where
    # no finger joint moved by more than 1.5 encoder counts since the last one, the motion
    # noise is scaled by this (0-1). 1: the same noise at every update (the paper's).
    still_noise_scale: float = 1.0
    # Beyond the paper, a motion noise that grows with the motion (as odometry's does): at each
    # update the noise is motion_noise_std times floor + (1 - floor) * min(1, d / s), d the
    # expected displacement's planar length and s motion_noise_std's x entry (m per update).
    # A still object's estimate then diffuses at the floor's share. 1: the paper's.
    motion_noise_floor: float = 1.0
    # Beyond the paper, a bound on how far the motion noise alone widens the cloud (mm, the
    # weighted standard deviation along x and along y): after the displacement and the noise,
    # the particles are drawn toward their weighted mean until the spread is at most the larger
    # of the cap and the spread before the update (a kernel shrinkage, as Liu and West's, 2001,
    # that keeps the mean). The readings still narrow or widen the cloud and move its mean. A
    # still object where no beam sees it then keeps a cloud of the cap's width instead of one
    # that grows with the square root of time. 0: no bound (the paper's).
    motion_spread_cap_mm: float = 0.0
    # Beyond the paper, "a finger that did not move keeps touching the object it touched": a
    # finger touches the estimate when the mean's footprint is within this gate (mm) of the
    # finger's pad or links, a flag set at every update at which one of the finger's joints
    # moved (by more than 1.5 encoder counts) and kept while none does. At an update at which
    # no joint of either finger moved, particles farther than the gate from a touching finger
    # get zero weight, as penetrating ones do (unless that would leave none). 0: no such check
    # (the paper's).
    still_contact_mm: float = 0.0
    # The check above applies only once no joint has moved for this long (s): 0 from the first
    # still update; longer leaves the pauses between a plan's actions, in which a pushed
    # object may still slide on, to the motion model and the readings.
    still_contact_after_s: float = 0.0
    resample_ess_fraction: float = 0.5
    reject_penetrating: bool = True
    fiducial_noise_std: float = 0.0005
    update_rate_hz: float = 30.0
    # The sensor model's beam: 0 = infinitesimal (the paper's); > 0 casts `cone_rays` rays in a
    # cone of this half-angle (deg) and takes the nearest hit, like the simulated VL6180X cone.
    cone_half_angle_deg: float = 0.0
    cone_rays: int = 7
    # The sensor model's per-sensor range offsets (mm, 8 values in the ToF order, added to the
    # beams' distances as the sensor adds its own): a calibration's result. [] = none.
    tof_offset_mm: list[float] = dc.field(default_factory=list)
    # "none": the sensor model above as given. Simulation only: "sweep" runs the calibration
    # against the hand (estimation/calibration.py) on the simulated sensors before the trial
    # and the filter uses its fit; "oracle" (an upper bound on what a calibration can give)
    # takes the simulated world's drawn cone half-angle and per-sensor offsets
    # (docs/realistic_world.md, "At the task's grasps").
    calibration: str = "none"
    seed: int = 1


# ----------------------------------------------------------------------------- controller
@dc.dataclass
class ControllerConfig:
    """Hybrid MPPI (paper section III-D, IV-B)."""

    rate_hz: float = 5.0
    samples: int = 297
    horizon: int = 10
    lambda_: float = 0.1
    c1: float = 0.1
    c2: float = 200.0
    switch_threshold: float = 0.25
    # rad of the motor shaft per horizon step: small against a free joint's response (a
    # 0.3 rad spool step flexes a free joint by ~20 deg and throws the object). Samples are
    # also rate-limited to servo.profile_velocity * horizon_step per step.
    motor_noise_std: float = 0.02
    # Perturb each sequence by a random walk (smooth ramps) instead of independent steps.
    random_walk_noise: bool = True
    # Also sample, per configuration, the 8 full-speed motor ramps (squeeze, release, roll).
    ramp_samples: bool = True
    # The rollout model (docs/controller.md): its plant time step (s), the object's base
    # ("planar": a PlanarJoint with viscous damping `rollout_planar_damping` (N s/m, N s/m,
    # N m s) standing in for table friction, and no table; "free": as the station, a free body
    # on feet with table contact) and its contact approximation (the station keeps plant.*;
    # "similar" follows the station's object more closely than "lagged", at 1.15x the cost per
    # benchmark decision and about 1.3x along a trial).
    rollout_time_step: float = 0.1
    rollout_object_base: str = "planar"
    rollout_planar_damping: list[float] = dc.field(default_factory=lambda: [10.0, 10.0, 0.05])
    # How the planar damping follows the object: "fixed" (rollout_planar_damping as given) or
    # "friction_load" (rollout_planar_damping is the default object's, ObjectConfig(): each
    # object gets it scaled by its table friction load object.mu_table * object.mass over
    # the default's, so a heavier or grippier object resists a push as much more as the
    # table's Coulomb friction does; the default object's is unchanged).
    rollout_damping_scaling: str = "fixed"
    rollout_contact_approximation: str = "similar"
    # The contact approximation of the rollout steps after the first control period (what
    # executes before the next decision is rolled out with rollout_contact_approximation):
    # "" = the same throughout; e.g. "lagged" costs less per step where only the ranking of
    # the samples' ends depends on it.
    rollout_contact_approximation_beyond_period: str = ""
    # The rollout plant's time step (s) after the first control period: 0 = rollout_time_step
    # throughout; e.g. 0.2 with horizon_step 0.2 steps the paper's 2 s lookahead in 11 plant
    # steps instead of 20 (the first period keeps rollout_time_step). A multiple of
    # rollout_time_step that divides horizon_step.
    rollout_time_step_beyond_period: float = 0.0
    # The approach's path to the preset grasp (hand/grasp.py, `approach_sequence`):
    # "distal_first" (distal, middle, proximal stages) or "least_overlap" (over-curl, the distal
    # joints to their limit first, where a kinematic sweep says it passes less deep into the
    # object: a box reached by a hook short of the joint limits).
    approach_path: str = "distal_first"
    # Close-phase contact from the servos (beyond the paper; 0 = off): the close phase also
    # stops winding a finger once its tendon tension has risen by this much (N) since the close
    # began, read from the servo's position lag (last command minus measured spool angle,
    # times servo.kp / tendon.spool_radius): the pad pressing on the object wherever the
    # estimate puts it. Off, a finger winds until its pad touches the object at the estimate,
    # and an estimate off away from a finger that already touches lets it shove the object.
    # 4 N: above a free finger's lag on the hand at close_rate (a spool angle up to two 30 Hz
    # status periods old: 2.7 N), below one blocked period's rise (8 N); docs/controller.md.
    close_contact_tension: float = 4.0
    # The close phase's spool rate (rad/s of the motor): how fast it winds a finger that does
    # not yet touch. With close_contact_tension, a blocked finger presses kp * close_rate /
    # (rate_hz * spool_radius) N harder at each decision before the stop can see it.
    close_rate: float = 0.1
    # Duration (s) of one MPPI horizon step (one action held), a multiple of
    # rollout_time_step; horizon * horizon_step is the lookahead (1.0 s). The controller
    # executes the plan's first 1 / (rate_hz * horizon_step) steps each period; with
    # horizon_step = 1 / rate_hz it is the paper's "execute the first action" (a 2 s
    # lookahead).
    horizon_step: float = 0.1
    # Nominal motor sequences are kept within slack_margin (rad of the motor) below the angle at
    # which the tendon is taut at the measured joints: a released finger is held by friction
    # on the object, not by its spring, and slack must be wound back before it pushes again.
    # Larger values let MPPI extend a fingertip by its spring (docs/hand_design.md).
    slack_margin: float = 0.05
    # Stall rule (beyond the paper): when, for `stall_decisions` decisions in a row, the
    # executed plan's predicted progress toward the goal exceeded the estimated progress by
    # more than `stall_shortfall` (m), the current configuration is set aside for one decision
    # (the cheapest other one is taken). The rollouts' optimism in stiction otherwise keeps a
    # stalled configuration forever under the 25 % rule. 0 turns the rule off (the paper).
    stall_decisions: int = 3
    stall_shortfall: float = 0.001
    # Push-force boost (beyond the paper; 1 = off): after `push_boost_decisions` decisions in a
    # row whose plan fell short of its predicted progress by more than `stall_shortfall`, the
    # controller raises the servos' Goal Current to `push_boost` times servo.current_limit
    # (its `motor_current_factor` output; at most servo.current_boost_max) and keeps it there
    # until the estimate is within `push_boost_release` (m) of the goal. The rollouts keep the
    # nominal current. A heavy or grippy object then gets the force a push needs to start.
    push_boost: float = 1.0
    push_boost_decisions: int = 3
    push_boost_release: float = 0.01
    # Adaptive rollout resistance (beyond the paper; 1 = off): after each decision whose plan
    # fell short of its predicted progress by more than `stall_shortfall`, the rollouts' planar
    # damping is multiplied by `rollout_damping_growth` (at most `rollout_damping_max_scale`
    # times rollout_planar_damping); after one that did not, divided by it (at least 1x). An
    # object that resists more than the model (a heavier or grippier one, the realistic world)
    # then gets the firmer pushes that a resisting model plans (docs/controller.md).
    rollout_damping_growth: float = 1.0
    rollout_damping_max_scale: float = 4.0
    # How the rollouts use the cores: `rollout_processes` persistent processes (the controller's
    # own plus helpers, each owning its rollout plant and contexts; one synchronisation per
    # batch), each running BatchEval on `workers` threads (OpenMP). See docs/controller.md.
    rollout_processes: int = 2
    workers: int = 1
    # Configuration costs: "averages" (the paper: roll out each configuration's cost-weighted
    # average sequence, one extra batch of 9) or "min_sample" (the cheapest sample's cost).
    selection: str = "averages"
    # When a decision's command takes effect in simulation: "next_period" (as on the hand: the
    # command computed from the measurements at t is applied from t + 1 / rate_hz) or
    # "instant" (at t, as if a decision took no time).
    latency: str = "next_period"
    # With "next_period" latency, start each decision's rollouts from the state predicted at
    # the time its plan takes effect (the rollout model runs the plan that executes meanwhile,
    # one period from the estimated state) instead of the state at the measurements.
    latency_compensation: bool = False
    # Decisions that run on the wall clock ("realtime": `trial --realtime`, the hardware path)
    # are anytime: their samples are rolled out in `realtime_chunks` batches, each holding a
    # share of every configuration's samples, and no batch starts that would end later than
    # `realtime_deadline` (a fraction of the control period) after the decision began, so a
    # loaded machine costs samples instead of periods (docs/controller.md, "Real time").
    # 0 = off: every sample, however late. Simulated trials ("inline") never use it.
    realtime_deadline: float = 0.85
    realtime_chunks: int = 6
    seed: int = 2


@dc.dataclass
class TaskConfig:
    """The paper's task: success when the object is within `success_distance` of the goal."""

    success_distance: float = 0.001
    # "x": the paper's test, the horizontal (x) distance to the goal; "xy": planar distance.
    success_axis: str = "x"
    timeout_after_contact: float = 60.0
    approach_duration: float = 6.0


# ----------------------------------------------------------------------------- simulated world
# A world field is a value, a [lo, hi] range drawn uniformly per trial from the trial's seed,
# or null (the nominal model's value).
WorldValue = typing.Union[list[float], float, int, None]


@dc.dataclass
class WorldConfig:
    """What the simulated station's world differs in from the models (drake_hand/station/world.py).

    Only the station (plant, ToF sensors, servos) sees these values; the estimator's sensor and
    motion models and the controller's rollouts keep the nominal fields above. Each field is a
    value, a [lo, hi] range sampled per trial from its seed, or null (nominal).
    """

    table_friction: WorldValue = None  # object-table Coulomb friction (replaces object.mu_table)
    pad_friction: WorldValue = None  # object-pad friction (replaces object.mu_fingertip)
    object_mass: WorldValue = None  # kg
    object_scale: WorldValue = None  # factor on every dimension of the object's shape
    tof_noise_std_mm: WorldValue = None
    tof_glitch_probability: WorldValue = None
    tof_cone_half_angle_deg: WorldValue = None
    servo_current_limit: WorldValue = None  # A
    # Per-sensor range offset (mm): a value is every sensor's; a range is drawn per sensor.
    tof_offset_mm: WorldValue = None
    # How far each sensor's beam points off its model direction (deg), about an axis across
    # the beam drawn per sensor (uniform in azimuth): a value is every sensor's tilt, a range
    # draws each sensor's tilt from it (lands in tof.mount_error_deg).
    tof_mount_error_deg: WorldValue = None
    # Each joint encoder's zero error (deg): a value is every joint's, a range is drawn per
    # joint (lands in encoders.offset_deg).
    encoder_offset_deg: WorldValue = None


@dc.dataclass
class Scenario:
    object: ObjectConfig = dc.field(default_factory=ObjectConfig)
    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    tendon: TendonConfig = dc.field(default_factory=TendonConfig)
    servo: ServoConfig = dc.field(default_factory=ServoConfig)
    encoders: EncoderConfig = dc.field(default_factory=EncoderConfig)
    tof: ToFConfig = dc.field(default_factory=ToFConfig)
    fingertip: FingertipConfig = dc.field(default_factory=FingertipConfig)
    estimator: EstimatorConfig = dc.field(default_factory=EstimatorConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    task: TaskConfig = dc.field(default_factory=TaskConfig)
    world: WorldConfig = dc.field(default_factory=WorldConfig)


# ----------------------------------------------------------------------------- loading
def default_scenario_path() -> Path:
    """The built-in default scenario (`diagrams/default.yaml`, shipped in the wheel)."""
    checkout = Path(__file__).resolve().parent.parent / "diagrams" / "default.yaml"
    if checkout.is_file():
        return checkout
    from importlib.resources import files

    return Path(str(files("drake_hand.scenarios") / "default.yaml"))


def scenario_file(name: str) -> Path:
    """A shipped scenario file by name (`diagrams/NAME`, in a checkout or the wheel)."""
    checkout = Path(__file__).resolve().parent.parent / "diagrams" / name
    if checkout.is_file():
        return checkout
    from importlib.resources import files

    return Path(str(files("drake_hand.scenarios") / name))


def with_overrides(scenario: Scenario, filename: str | Path) -> Scenario:
    """`scenario` with the fields of the YAML file `filename` on top (a new object)."""
    out = yaml_load_typed(schema=Scenario, filename=str(filename), defaults=scenario)
    validate(out)
    return out


#: The fields a ToF calibration file (`drake-hand calibrate --out`) sets, all in `estimator:`.
CALIBRATION_FIELDS = ("tof_offset_mm", "cone_half_angle_deg")


def with_calibration(scenario: Scenario, filename: str | Path) -> Scenario:
    """`scenario` with the ToF calibration of the YAML file `filename` on top (a new object).
    The file sets only `estimator.tof_offset_mm` and `estimator.cone_half_angle_deg`; anything
    else, or a scenario whose `estimator.calibration` would replace them, is refused with one
    line (ScenarioError)."""
    path = Path(filename)
    if not path.is_file():
        raise ScenarioError(f"calibration file not found: {path}")
    text = _read_text(path)
    raw = _parse_mapping(path.name, text)
    est = raw.get("estimator")
    extra = sorted(set(raw) - {"estimator"}) or (
        sorted(set(est) - set(CALIBRATION_FIELDS)) if isinstance(est, dict) else ["estimator"])
    if extra or not est:
        raise ScenarioError(f"{path.name}: a calibration sets only estimator."
                            f"{' and estimator.'.join(CALIBRATION_FIELDS)}; it has "
                            f"{', '.join(map(str, extra)) or 'neither'}")
    if scenario.estimator.calibration != "none":
        raise ScenarioError(f"estimator.calibration = {scenario.estimator.calibration!r} would "
                            f"replace the calibration of {path.name}; use 'none' with it")
    out = _load_onto(scenario, path.name, text, raw)
    validate(out)
    return out


def load_scenario(filename: str | Path | None = None, data: str | None = None,
                  data_name: str = "scenario text") -> Scenario:
    """Loads and validates a scenario; `filename=None` gives the default scenario.

    `data` (YAML text) overrides fields on top of the file, as in Drake's hardware_sim; errors
    in its YAML or types name it `data_name` (the CLI passes "--scenario-text").
    Raises ScenarioError with a one-line message naming the field and the value on bad input:
    malformed YAML, an empty, null or binary file, a wrong type anywhere, a non-finite number in
    any float or list field, a zero or negative rate, count, duration or gain, a bad range.
    """
    path = Path(filename) if filename is not None else default_scenario_path()
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    scenario = Scenario()
    sources = [(path.name, _read_text(path))] + ([(data_name, data)] if data else [])
    for source, text in sources:
        scenario = _load_onto(scenario, source, text, _parse_mapping(source, text))
    validate(scenario)
    return scenario


def _load_onto(scenario: Scenario, source: str, text: str, raw: dict) -> Scenario:
    """The YAML `text` (parsed: `raw`) loaded on top of `scenario` (not validated), every
    type checked first; ScenarioError (one line naming `source`) otherwise."""
    _check_types(raw, Scenario, "", source)
    try:
        return yaml_load_typed(schema=Scenario, data=text, defaults=scenario)
    except Exception as e:  # anything _check_types did not foresee: still one line
        raise ScenarioError(f"{source}: {_first_line(e)}") from None


def _read_text(path: Path) -> str:
    raw = path.read_bytes()
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path.name}: not a YAML text file (byte 0x{raw[e.start]:02X} at "
                            f"offset {e.start} is not UTF-8)") from None


def _construct_tagged(loader, suffix, node):
    """A Drake variant tag (``!Cylinder {...}``) as ``{"_tag": "Cylinder", ...}``."""
    import yaml

    if isinstance(node, yaml.MappingNode):
        value = loader.construct_mapping(node, deep=True)
    elif isinstance(node, yaml.SequenceNode):
        value = {"_value": loader.construct_sequence(node, deep=True)}
    else:
        value = {"_value": loader.construct_scalar(node)}
    return {"_tag": suffix, **value}


@functools.cache
def _any_tag_loader():
    """A PyYAML SafeLoader that keeps Drake's variant tags (see `_construct_tagged`)."""
    import yaml

    class AnyTagLoader(yaml.SafeLoader):
        pass

    AnyTagLoader.add_multi_constructor("!", _construct_tagged)
    return AnyTagLoader


def _parse_mapping(source: str, text: str) -> dict:
    """The YAML document as a dict; ScenarioError (one line) for syntax errors, an empty or
    null document, or a root that is not a mapping."""
    import yaml

    if "\x00" in text:
        raise ScenarioError(f"{source}: not a YAML text file (contains NUL bytes)")
    try:
        raw = yaml.load(text, Loader=_any_tag_loader())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or _first_line(e)
        raise ScenarioError(f"{source}: malformed YAML{where}: {problem}") from None
    if raw is None:
        raise ScenarioError(f"{source}: empty (or null) document: expected a mapping of "
                            "sections such as object:, servo:, estimator:")
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: the document is {raw!r:.60}: expected a mapping of "
                            "sections such as object:, servo:, estimator:")
    return raw


def _type_name(tp) -> str:
    if tp is type(None):
        return "null"
    if typing.get_origin(tp) is not None:
        return str(tp).replace("typing.", "")
    return getattr(tp, "__name__", str(tp))


def _check_types(raw, schema, prefix: str, source: str) -> None:
    """Walk the raw YAML mapping along the dataclass `schema`: every key known, every value of
    the field's type (float: a number; int: an integer; str; bool; list[float]: a list of
    numbers; a nested dataclass: a mapping). Raises ScenarioError "field = value: why"."""
    if not isinstance(raw, dict):
        raise ScenarioError(f"{prefix or source} = {raw!r}: must be a mapping of fields of "
                            f"{schema.__name__}")
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        if key == "_tag":
            continue
        name = f"{prefix}.{key}" if prefix else str(key)
        if key not in hints:
            raise ScenarioError(f"{name} = {value!r}: not a field of {schema.__name__} "
                                f"(fields: {', '.join(hints)})")
        _check_value(value, hints[key], name, source)


def _show(value) -> str:
    """A raw YAML value as the user wrote it (variant tags as ``!Tag {...}``)."""
    if isinstance(value, dict) and "_tag" in value:
        rest = {k: v for k, v in value.items() if k != "_tag"}
        return f"!{value['_tag']} {rest}"
    return repr(value)


def _check_value(value, tp, name: str, source: str) -> None:
    def bad(why):
        raise ScenarioError(f"{name} = {_show(value)}: {why}")

    origin = typing.get_origin(tp)
    if dc.is_dataclass(tp):
        _check_types(value, tp, name, source)
    elif origin is typing.Union:
        args = [t for t in typing.get_args(tp) if t is not type(None)]
        if value is None and len(args) < len(typing.get_args(tp)):
            return  # Optional / a union with None
        if not all(dc.is_dataclass(t) for t in args):  # e.g. Union[list[float], float, None]
            for t in args:
                try:
                    _check_value(value, t, name, source)
                    return
                except ScenarioError:
                    pass
            bad("must be " + " or ".join(_type_name(t) for t in typing.get_args(tp)))
        options = {t.__name__: t for t in args}
        if not isinstance(value, dict):
            bad(f"must be one of !{', !'.join(options)} with its fields")
        tag = value.get("_tag")
        if tag is not None and tag not in options:
            bad(f"unknown type !{tag}: expected one of !{', !'.join(options)}")
        if tag is not None:
            _check_types(value, options[tag], f"{name}({tag})", source)
    elif tp is bool:
        if not isinstance(value, bool):
            bad("must be true or false")
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            bad("must be a number")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            bad("must be an integer")
    elif tp is str:
        if not isinstance(value, str):
            bad("must be a string")
    elif origin is list:
        (item,) = typing.get_args(tp)
        if not isinstance(value, list):
            bad(f"must be a list of {_type_name(item)}")
        for i, v in enumerate(value):
            _check_value(v, item, f"{name}[{i}]", source)


def load_hardware_config(filename: str | Path | None = None) -> HardwareConfig:
    """Loads and validates the driver's HardwareConfig YAML (default:
    diagrams/hardware_config.yaml). Raises ConfigError (one line, naming the field) on unknown
    keys, wrong types or bad values."""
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


def _first_line(e: Exception) -> str:
    return str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ScenarioError(f"{name} = {value!r}: must be a positive number")


def _unit_interval(name: str, value: float) -> None:
    if not 0 <= value <= 1:
        raise ScenarioError(f"{name} must be in [0, 1], got {value}")


def _one_of(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ScenarioError(f"{name} = {value!r}: must be one of {', '.join(allowed)}")


def _length(name: str, value: list, n: int) -> None:
    if len(value) != n:
        raise ScenarioError(f"{name} = {value!r}: must have {n} entries, has {len(value)}")


#: Fields that must be > 0 wherever they appear (rates, counts, durations, gains), by name or
#: by suffix; lists named here must have every entry > 0. Checked by `check_fields`.
POSITIVE_FIELDS = ("num_particles", "samples", "horizon", "cone_rays", "workers", "bits",
                   "kp", "c1", "c2", "lambda_", "sigma_mm", "spool_radius", "moment_arms",
                   "initial_std", "rollout_planar_damping", "counts_per_revolution",
                   "torque_constant", "current_limit", "success_distance", "mass",
                   "realtime_chunks", "close_rate")
POSITIVE_SUFFIXES = ("_hz", "time_step", "_period", "_duration", "timeout", "timeout_after_contact",
                     "horizon_step", "_max_mm")
#: Fields that must be >= 0 (standard deviations, probabilities, margins, damping gains); a
#: name here overrides a positive suffix (0 may mean "off").
NON_NEGATIVE_FIELDS = ("kd", "noise_std_mm", "motion_noise_std", "fiducial_noise_std",
                       "motion_spread_cap_mm", "still_contact_mm", "still_contact_after_s",
                       "glitch_probability", "slack_margin", "profile_velocity", "stall_decisions",
                       "min_range_mm", "cone_half_angle_deg", "mu_table",
                       "mu_fingertip", "seed", "rollout_time_step_beyond_period",
                       "close_contact_tension")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_fields(obj, prefix: str) -> None:
    """Generic walk over a scenario dataclass: every float (and every number in a list) finite;
    the fields of `POSITIVE_FIELDS` / `POSITIVE_SUFFIXES` > 0, of `NON_NEGATIVE_FIELDS` >= 0.
    Raises ScenarioError "field = value: why" for the first bad one."""
    for f in dc.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}.{f.name}"
        if dc.is_dataclass(value):
            check_fields(value, name)
            continue
        items = list(enumerate(value)) if isinstance(value, list) else [(None, value)]
        non_negative = f.name in NON_NEGATIVE_FIELDS
        positive = not non_negative and (f.name in POSITIVE_FIELDS
                                         or f.name.endswith(POSITIVE_SUFFIXES))
        for i, v in items:
            if not _is_number(v):
                continue
            where = name if i is None else f"{name}[{i}]"
            if not math.isfinite(v):
                raise ScenarioError(f"{where} = {v!r}: must be a finite number")
            if positive and v <= 0:
                raise ScenarioError(f"{where} = {v!r}: must be a positive number")
            if non_negative and v < 0:
                raise ScenarioError(f"{where} = {v!r}: must be >= 0")


def validate(s: Scenario) -> None:
    """Checks every field (`check_fields`), then ranges and enumerations; raises ScenarioError
    naming the first bad field and its value."""
    for f in dc.fields(s):
        section = getattr(s, f.name)
        if f.name == "servo":
            continue  # ServoConfig.validate below names its own fields
        if dc.is_dataclass(section):
            check_fields(section, f.name)
    shape = s.object.shape
    kind = type(shape).__name__
    if isinstance(shape, Box):
        _length("object.shape.size", shape.size, 3)
        for i, v in enumerate(shape.size):
            _positive(f"object.shape.size[{i}]", v)
    else:
        _positive(f"object.shape({kind}).radius", shape.radius)
    if isinstance(shape, Cylinder):
        _positive("object.shape(Cylinder).height", shape.height)
    if isinstance(shape, Capsule):
        _positive("object.shape(Capsule).length", shape.length)
    _length("object.initial_xy", s.object.initial_xy, 2)
    _length("object.goal_xy", s.object.goal_xy, 2)
    _positive("object.mu_table", s.object.mu_table)
    _positive("object.mu_fingertip", s.object.mu_fingertip)
    _one_of("plant.discrete_contact_approximation", s.plant.discrete_contact_approximation,
            ("sap", "similar", "lagged"))
    _length("tendon.moment_arms", s.tendon.moment_arms, 3)
    try:
        s.servo.validate("servo")
    except ConfigError as e:
        raise ScenarioError(str(e)) from None
    if not 1 <= s.encoders.bits <= 16:
        raise ScenarioError(f"encoders.bits = {s.encoders.bits!r}: must be in 1..16")
    if s.encoders.offset_deg:
        _length("encoders.offset_deg", s.encoders.offset_deg, 6)
        if not all(math.isfinite(v) and abs(v) <= MAX_ENCODER_OFFSET_DEG
                   for v in s.encoders.offset_deg):
            raise ScenarioError(f"encoders.offset_deg values must be finite and within "
                                f"+-{MAX_ENCODER_OFFSET_DEG:g} deg, got {s.encoders.offset_deg}")
    t = s.tof
    _unit_interval("tof.glitch_probability", t.glitch_probability)
    if not 0 <= t.min_range_mm < t.max_range_mm <= 255:
        raise ScenarioError(
            f"tof.min_range_mm/max_range_mm must satisfy 0 <= min < max <= 255, "
            f"got {t.min_range_mm}/{t.max_range_mm}")
    if not 0 <= t.cone_half_angle_deg < 45:
        raise ScenarioError(f"tof.cone_half_angle_deg must be in [0, 45), got {t.cone_half_angle_deg}")
    if t.cone_rays < 1:
        raise ScenarioError(f"tof.cone_rays must be >= 1, got {t.cone_rays}")
    _one_of("tof.mode", t.mode, ("proximity", "tactile"))
    if t.offset_mm:
        _length("tof.offset_mm", t.offset_mm, 8)
    if t.mount_error_deg:
        _length("tof.mount_error_deg", t.mount_error_deg, 16)
        if not all(math.isfinite(v) and abs(v) <= MAX_MOUNT_ERROR_DEG
                   for v in t.mount_error_deg):
            raise ScenarioError(f"tof.mount_error_deg values must be finite and within "
                                f"+-{MAX_MOUNT_ERROR_DEG:g} deg, got {t.mount_error_deg}")
    _positive("tof.d_tact_max_mm", t.d_tact_max_mm)
    _validate_fingertip(s.fingertip)
    e = s.estimator
    _one_of("estimator.sensing", e.sensing, ("proximity", "tactile", "fiducial"))
    _one_of("estimator.motion_model", e.motion_model, ("replay", "controller"))
    _one_of("estimator.state", e.state, ("xy", "xytheta"))
    _one_of("estimator.motion_mixture", e.motion_mixture, ("none", "fixed", "adaptive"))
    _unit_interval("estimator.still_noise_scale", e.still_noise_scale)
    _unit_interval("estimator.motion_noise_floor", e.motion_noise_floor)
    for name in ("motion_contact_gate_mm", "still_contact_mm"):
        if not 0.0 <= getattr(e, name) <= MAX_CONTACT_GATE_MM:
            raise ScenarioError(f"estimator.{name} must be in [0, {MAX_CONTACT_GATE_MM:g}] "
                                f"(mm), got {getattr(e, name)}")
    _length("estimator.stay_share_bounds", e.stay_share_bounds, 2)
    lo, hi = e.stay_share_bounds
    if not 0 <= lo <= e.stay_share <= hi <= 1:
        raise ScenarioError(f"estimator.stay_share_bounds {e.stay_share_bounds} must hold "
                            f"estimator.stay_share {e.stay_share} within [0, 1]")
    if e.num_particles < 1:
        raise ScenarioError(f"estimator.num_particles must be >= 1, got {e.num_particles}")
    _positive("estimator.sigma_mm", e.sigma_mm)
    if not (0 <= e.w1 <= 1 and 0 <= e.w2 <= 1 and abs(e.w1 + e.w2 - 1) < 1e-9):
        raise ScenarioError(f"estimator.w1 + estimator.w2 must be 1 with both in [0, 1], got {e.w1}, {e.w2}")
    if not 0 < e.resample_ess_fraction <= 1:
        raise ScenarioError(f"estimator.resample_ess_fraction must be in (0, 1], got {e.resample_ess_fraction}")
    _length("estimator.initial_std", e.initial_std, 3)
    _length("estimator.motion_noise_std", e.motion_noise_std, 3)
    _length("estimator.motion_finger_gains", e.motion_finger_gains, 2)
    if e.tof_offset_mm:
        _length("estimator.tof_offset_mm", e.tof_offset_mm, 8)
    _one_of("estimator.calibration", e.calibration, ("none", "sweep", "oracle"))
    if not all(math.isfinite(g) and g >= 0 for g in e.motion_finger_gains) or not any(
            e.motion_finger_gains):
        raise ScenarioError("estimator.motion_finger_gains must be two finite gains >= 0, not "
                            f"both 0, got {e.motion_finger_gains}")
    c = s.controller
    _positive("controller.rate_hz", c.rate_hz)
    if c.samples < 9:
        raise ScenarioError(f"controller.samples must be >= 9 (one per brake configuration), got {c.samples}")
    if c.horizon < 1:
        raise ScenarioError(f"controller.horizon must be >= 1, got {c.horizon}")
    _positive("controller.lambda_", c.lambda_)
    _positive("controller.rollout_time_step", c.rollout_time_step)
    _one_of("controller.rollout_object_base", c.rollout_object_base, ("free", "planar"))
    _positive("controller.horizon_step", c.horizon_step)
    _positive("controller.slack_margin", c.slack_margin)
    if c.stall_decisions < 0:
        raise ScenarioError(f"controller.stall_decisions must be >= 0, got {c.stall_decisions}")
    _positive("controller.stall_shortfall", c.stall_shortfall)
    if not (math.isfinite(c.push_boost) and 1.0 <= c.push_boost <= s.servo.current_boost_max):
        raise ScenarioError(f"controller.push_boost = {c.push_boost!r}: must be in [1, "
                            f"servo.current_boost_max = {s.servo.current_boost_max!r}]")
    _positive("controller.push_boost_decisions", c.push_boost_decisions)
    _positive("controller.push_boost_release", c.push_boost_release)
    _one_of("controller.rollout_contact_approximation", c.rollout_contact_approximation,
            ("sap", "similar", "lagged"))
    _one_of("controller.approach_path", c.approach_path, ("distal_first", "least_overlap"))
    _one_of("controller.rollout_contact_approximation_beyond_period",
            c.rollout_contact_approximation_beyond_period, ("", "sap", "similar", "lagged"))
    _length("controller.rollout_planar_damping", c.rollout_planar_damping, 3)
    _one_of("controller.rollout_damping_scaling", c.rollout_damping_scaling,
            ("fixed", "friction_load"))
    _one_of("controller.selection", c.selection, ("averages", "min_sample"))
    _one_of("controller.latency", c.latency, ("next_period", "instant"))
    if c.latency_compensation and c.latency != "next_period":
        raise ScenarioError("controller.latency_compensation needs controller.latency "
                            f"next_period, got {c.latency!r}")
    if c.rollout_processes < 1:
        raise ScenarioError(
            f"controller.rollout_processes must be >= 1, got {c.rollout_processes}")
    steps = c.horizon_step / c.rollout_time_step
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
        raise ScenarioError(
            f"controller.horizon_step must be a multiple of controller.rollout_time_step, got "
            f"{c.horizon_step} and {c.rollout_time_step}")
    beyond = c.rollout_time_step_beyond_period
    if beyond > 0:
        steps = c.horizon_step / beyond
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1 or beyond < c.rollout_time_step:
            raise ScenarioError(
                "controller.rollout_time_step_beyond_period must divide controller.horizon_step "
                f"and be >= controller.rollout_time_step, got {beyond} (horizon_step "
                f"{c.horizon_step}, rollout_time_step {c.rollout_time_step})")
    if not 0 <= c.realtime_deadline <= 1:
        raise ScenarioError(
            f"controller.realtime_deadline must be in [0, 1] (of the period), got {c.realtime_deadline}")
    if c.rollout_damping_growth < 1 or c.rollout_damping_max_scale < 1:
        raise ScenarioError(
            "controller.rollout_damping_growth and controller.rollout_damping_max_scale must be "
            f">= 1, got {c.rollout_damping_growth} and {c.rollout_damping_max_scale}")
    if c.rollout_damping_growth > 1 and c.rollout_object_base != "planar":
        raise ScenarioError("controller.rollout_damping_growth needs controller.rollout_object_base "
                            f"planar, got {c.rollout_object_base!r}")
    if not 0 <= c.switch_threshold < 1:
        raise ScenarioError(f"controller.switch_threshold must be in [0, 1), got {c.switch_threshold}")
    _positive("task.success_distance", s.task.success_distance)
    _one_of("task.success_axis", s.task.success_axis, ("x", "xy"))
    _positive("task.timeout_after_contact", s.task.timeout_after_contact)
    _validate_world(s.world)


def _validate_fingertip(f: FingertipConfig) -> None:
    lo, hi = FINGERTIP_MODULE_RANGE_DEG
    if not FINGERTIP_MIN_SPACING_DEG <= f.tof_spacing_deg <= (hi - lo) / 3:
        raise ScenarioError(
            f"fingertip.tof_spacing_deg = {f.tof_spacing_deg!r}: must be in "
            f"[{FINGERTIP_MIN_SPACING_DEG:g}, {(hi - lo) / 3:g}] (modules 4.8 mm long on a "
            "15 mm arc, all on the fingertip)")
    half = 1.5 * f.tof_spacing_deg
    if not lo + half <= f.tof_arc_tilt_deg <= hi - half:
        raise ScenarioError(
            f"fingertip.tof_arc_tilt_deg = {f.tof_arc_tilt_deg!r}: must be in "
            f"[{lo + half:g}, {hi - half:g}] with fingertip.tof_spacing_deg = "
            f"{f.tof_spacing_deg:g} (every module between {lo:g} and {hi:g} deg, off the "
            "tip link)")


# (field, lowest allowed, highest allowed, lowest inclusive)
_WORLD_BOUNDS = {
    "table_friction": (0.0, math.inf, False), "pad_friction": (0.0, math.inf, False),
    "object_mass": (0.0, math.inf, False), "object_scale": (0.0, math.inf, False),
    "tof_noise_std_mm": (0.0, math.inf, True), "tof_glitch_probability": (0.0, 1.0, True),
    "tof_cone_half_angle_deg": (0.0, 45.0, True),
    "servo_current_limit": (0.0, math.inf, False),
    "tof_offset_mm": (-math.inf, math.inf, True),
    "tof_mount_error_deg": (0.0, MAX_MOUNT_ERROR_DEG, True),
    "encoder_offset_deg": (-MAX_ENCODER_OFFSET_DEG, MAX_ENCODER_OFFSET_DEG, True),
}


def _validate_world(w: WorldConfig) -> None:
    for f in dc.fields(w):
        v = getattr(w, f.name)
        if v is None:
            continue
        lo, hi, inclusive = _WORLD_BOUNDS[f.name]
        values = v if isinstance(v, list) else [v]
        if isinstance(v, list) and (len(v) != 2 or v[0] > v[1]):
            raise ScenarioError(f"world.{f.name} must be a value or [lo, hi] with lo <= hi, "
                                f"got {v!r}")
        for x in values:
            ok = math.isfinite(x) and (x >= lo if inclusive else x > lo) and x <= hi
            if not ok or (f.name == "tof_cone_half_angle_deg" and x >= hi):
                bound = f"{'>=' if inclusive else '>'} {lo}" + (f" and <= {hi}"
                                                                  if math.isfinite(hi) else "")
                raise ScenarioError(f"world.{f.name} values must be {bound}, got {v!r}")
