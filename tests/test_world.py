"""The simulated world differs from the models: `world:` values and ranges reach the station
only; friction fields set the coefficient of the contact they name."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Role

from drake_hand.experiments.trial import build_trial_diagram
from drake_hand.hand.plant import make_hand_plant
from drake_hand.scenario import Cylinder, ScenarioError, load_scenario
from drake_hand.station.world import sample_world, station_scenario


def test_sample_world_ranges_from_the_seed():
    s = load_scenario(data="world: {table_friction: [0.2, 0.5], object_mass: 0.2, "
                           "tof_noise_std_mm: [1.0, 5.0]}")
    a = sample_world(s.world, 10000)
    assert set(a) == {"table_friction", "object_mass", "tof_noise_std_mm"}
    assert 0.2 <= a["table_friction"] <= 0.5 and 1.0 <= a["tof_noise_std_mm"] <= 5.0
    assert a["object_mass"] == 0.2  # a value is a value
    assert sample_world(s.world, 10000) == a  # the seed's draw
    draws = [sample_world(s.world, k)["table_friction"] for k in range(200)]
    assert len(set(draws)) == 200 and min(draws) < 0.22 and max(draws) > 0.48
    # adding a range to one field leaves the others' draws unchanged
    s2 = load_scenario(data="world: {table_friction: [0.2, 0.5], object_mass: [0.1, 0.3], "
                            "tof_noise_std_mm: [1.0, 5.0]}")
    b = sample_world(s2.world, 10000)
    assert b["table_friction"] == a["table_friction"]
    assert b["tof_noise_std_mm"] == a["tof_noise_std_mm"]
    assert sample_world(load_scenario().world, 3) == {}


@pytest.mark.parametrize("text, field", [
    ("world: {table_friction: [0.5, 0.2]}", "world.table_friction"),
    ("world: {table_friction: [0.1, 0.2, 0.3]}", "world.table_friction"),
    ("world: {object_mass: 0}", "world.object_mass"),
    ("world: {tof_glitch_probability: [0.0, 1.5]}", "world.tof_glitch_probability"),
    ("world: {tof_cone_half_angle_deg: 45}", "world.tof_cone_half_angle_deg"),
    ("world: {tof_mount_error_deg: [-1.0, 2.0]}", "world.tof_mount_error_deg"),
    ("world: {tof_mount_error_deg: 25.0}", "world.tof_mount_error_deg"),
    ("tof: {mount_error_deg: [1.0, 2.0]}", "tof.mount_error_deg"),
    ("tof: {mount_error_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "
     "0.0, 0.0, 30.0]}", "tof.mount_error_deg"),
])
def test_bad_world_names_the_field(text, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario(data=text)


def _frictions(scenario):
    plant, sg, h, d = make_hand_plant(scenario)
    inspector = sg.model_inspector()
    out = {}
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        f = inspector.GetProximityProperties(gid).GetProperty("material", "coulomb_friction")
        out[inspector.GetName(gid)] = f.static_friction()
    return out


def test_friction_fields_set_both_sides_of_the_contact():
    f = _frictions(load_scenario(data="object: {mu_table: 0.6, mu_fingertip: 0.9}"))
    # object-table: the feet and the table; object-pad: the object's side and both tips, so
    # Drake's 2ab/(a+b) gives the scenario's value (before: 0.6 with the table's 0.3 gave 0.4)
    assert f["table::table_collision"] == 0.6
    assert all(f[f"object::object_foot{i}"] == 0.6 for i in range(4))
    assert f["hand::left_tip_collision"] == f["hand::right_tip_collision"] == 0.9
    assert f["object::object_side"] == 0.9
    assert f["hand::left_link0_collision"] == 0.5  # the links keep the model's value


def test_world_reaches_the_station_not_the_models():
    s = load_scenario(data="world: {object_mass: 0.3, object_scale: 1.1, table_friction: 0.7, "
                           "tof_noise_std_mm: 4.0, servo_current_limit: [0.25, 0.35]}")
    s.estimator.num_particles = 50
    world = sample_world(s.world, 10001)
    st = station_scenario(s, world)
    assert st.object.mass == 0.3 and st.object.mu_table == 0.7 and st.tof.noise_std_mm == 4.0
    assert isinstance(st.object.shape, Cylinder)
    assert (st.object.shape.radius, st.object.shape.height) == pytest.approx((0.044, 0.154))
    assert 0.25 <= st.servo.current_limit <= 0.35
    assert s.object.mass == 0.15  # the nominal scenario is not changed
    parts = build_trial_diagram(s, world=world)
    plant = parts.station.GetSubsystemByName("plant")
    ctx = plant.CreateDefaultContext()
    body = plant.GetBodyByName("object")
    assert body.get_mass(ctx) == pytest.approx(0.3)
    limit = plant.get_joint_actuator(plant.GetJointActuatorByName("left_motor").index())
    assert limit.effort_limit() == pytest.approx(st.servo.current_limit * s.servo.torque_constant)
    tof = parts.station.GetSubsystemByName("tof_sensors")
    assert tof._cfg.noise_std_mm == 4.0
    # the estimator and the controller keep the nominal models
    assert parts.estimator._scenario.object.mass == 0.15
    assert parts.estimator._radius == pytest.approx(0.04)
    assert parts.controller._scenario.object.mu_table == 0.3
    assert parts.controller._scenario.servo.current_limit == 0.3


def test_world_trial_records_its_draw():
    from drake_hand.experiments.trial import run_trial

    s = load_scenario("diagrams/realistic.yaml")
    s.estimator.sensing = "fiducial"
    r = run_trial(s, seed=10002, progress=False, max_time=0.5)
    assert r["world"] == sample_world(s.world, 10002) and r["world"]
    assert r["seeds"]["world"][0] == 10002
    np.testing.assert_allclose(r["series"]["t"][0], 0.0)


def test_tof_offset_per_sensor():
    s = load_scenario(data="world: {tof_offset_mm: [-3.0, 3.0]}")
    w = sample_world(s.world, 10000)
    assert len(w["tof_offset_mm"]) == 8 and len(set(w["tof_offset_mm"])) == 8
    assert all(-3.0 <= v <= 3.0 for v in w["tof_offset_mm"])
    assert sample_world(load_scenario(data="world: {tof_offset_mm: 2.0}").world, 1)[
        "tof_offset_mm"] == [2.0] * 8
    with pytest.raises(ScenarioError, match=r"tof\.offset_mm"):
        load_scenario(data="tof: {offset_mm: [1.0, 2.0]}")


def test_mount_errors_tilt_each_beam_by_its_draw():
    """Each sensor's beam turns by the tilt drawn for it (the angle between the mounted and the
    design direction, closed form), about an axis across the beam; the origins stay; the other
    fields' draws are those of the world without the tilts; the filter's model keeps the
    design's beams."""
    from drake_hand.estimation.particle_filter import ParticleFilterEstimator
    from drake_hand.experiments.bench import GraspData
    from drake_hand.hand.grasp import preset_grasp

    base = load_scenario("diagrams/realistic.yaml")
    s = load_scenario("diagrams/realistic_mounting.yaml")
    w = sample_world(s.world, 10003)
    rot = np.asarray(w.pop("tof_mount_error_deg")).reshape(8, 2)
    assert w == sample_world(base.world, 10003)  # the same world, plus the tilts
    tilt = np.hypot(rot[:, 0], rot[:, 1])
    assert np.all((tilt >= 0.0) & (tilt <= 3.0 + 1e-9)) and len(set(tilt)) == 8
    station = station_scenario(s, sample_world(s.world, 10003))
    q = preset_grasp(s)
    rays = []
    for g in (GraspData(s), GraspData(station)):
        for j, v in zip(g.h.joints, q):
            j.set_angle(g.ctx, float(v))
        rays.append(g.beams.rays_from_plant(g.plant, g.ctx))
    (o0, d0), (o1, d1) = rays
    angle = np.degrees(np.arccos(np.clip(np.sum(d0 * d1, axis=1), -1.0, 1.0)))
    # Rx(a) Ry(b) turns z by arccos(cos a cos b): the root sum of squares for small angles.
    want = np.degrees(np.arccos(np.cos(np.radians(rot[:, 0])) * np.cos(np.radians(rot[:, 1]))))
    np.testing.assert_allclose(angle, want, atol=1e-6)
    np.testing.assert_allclose(angle, tilt, rtol=2e-3)
    np.testing.assert_allclose(o1, o0, atol=1e-15)
    est = ParticleFilterEstimator(s)  # the nominal scenario: the design's directions
    np.testing.assert_allclose(est._sensor.hand_view(q).directions, d0, atol=1e-12)


def test_mount_errors_reach_the_station_sensors(scenario, harness_factory):
    """The station's sensors cast the mounted beams: their noise-free readings are the mounted
    geometry's distances, and those differ from the design's where a beam meets the object's
    curved side off its axis."""
    from drake_hand.experiments.bench import GraspData
    from drake_hand.sensing.beams import BeamGeometry

    scenario.tof.noise_std_mm = 0.0
    scenario.tof.glitch_probability = 0.0
    scenario.tof.mount_error_deg = [3.0, -2.0] * 8
    plant, sg, handles, _ = make_hand_plant(scenario)
    o, d = BeamGeometry.from_plant(plant, sg, handles).rays_from_plant(
        plant, plant.CreateDefaultContext())
    scenario.object.initial_xy = list((o[1] + 0.07 * d[1])[:2])  # in front of beams 0-2
    h = harness_factory(scenario)  # the readings of the initial state (its first sample)
    true = np.asarray(h.out("sim.tof_range_true"))
    q, pose = h.q(), np.asarray(h.out("sim.object_pose"))
    mounted, design = GraspData(scenario), GraspData(load_scenario())
    np.testing.assert_allclose(true, np.minimum(mounted.true_mm(q, pose), 255.0), atol=1e-9)
    assert np.sum(true < 150) >= 2, true
    assert np.max(np.abs(true - np.minimum(design.true_mm(q, pose), 255.0))) > 1.0


def test_tof_offset_shifts_readings(scenario, harness_factory):
    """A noise-free sensor reads the true distance plus its own offset."""
    from drake_hand.hand.plant import make_hand_plant
    from drake_hand.sensing.beams import BeamGeometry

    offsets = [0.0, 1.0, 2.0, 3.0, -1.0, -2.0, -3.0, 4.0]
    scenario.tof.offset_mm = offsets
    plant, sg, handles, _ = make_hand_plant(scenario)
    o, d = BeamGeometry.from_plant(plant, sg, handles).rays_from_plant(
        plant, plant.CreateDefaultContext())
    scenario.object.initial_xy = list((o[1] + 0.07 * d[1])[:2])  # in front of beams 0-2
    h = harness_factory(scenario)
    h.advance(0.05)
    z, true = h.out("hand.tof_range_measured"), h.out("sim.tof_range_true")
    seen = true < 150
    assert seen.sum() >= 2, true
    np.testing.assert_allclose(z[seen], np.round(true[seen] + np.asarray(offsets)[seen]),
                               atol=1.0)
    assert np.any(np.abs(z[seen] - true[seen]) > 1.5)  # the offsets are there


def test_calibration_gives_the_filter_the_drawn_sensors():
    """`estimator.calibration: oracle` hands the filter the station's drawn cone and offsets
    (and nothing else), `sweep` fits them close; the default keeps the nominal thin beam; the
    hardware path refuses both."""
    from drake_hand.experiments.trial import calibrated_model

    s = load_scenario("diagrams/realistic.yaml")
    s.estimator.num_particles = 50
    world = sample_world(s.world, 10003)
    nominal = build_trial_diagram(s, world=world).estimator._sensor
    assert not nominal._use_cone and not np.any(nominal._offset_m)
    s.estimator.calibration = "oracle"
    parts = build_trial_diagram(s, world=world)
    sensor, model = parts.estimator._sensor, parts.estimator._scenario
    assert sensor._cone == pytest.approx(np.deg2rad(world["tof_cone_half_angle_deg"]))
    np.testing.assert_allclose(sensor._offset_m * 1e3, world["tof_offset_mm"])
    assert model.object.mass == 0.15 and model.tof.noise_std_mm == s.tof.noise_std_mm
    with pytest.raises(ScenarioError, match="estimator.calibration"):
        calibrated_model(s, s, hardware=True)
    # "sweep": the filter's calibration is fitted from the drawn sensors before the trial
    s.estimator.calibration = "sweep"
    sensor = build_trial_diagram(s, world=world).estimator._sensor
    assert np.rad2deg(sensor._cone) == pytest.approx(world["tof_cone_half_angle_deg"], abs=1.0)
    np.testing.assert_allclose(sensor._offset_m * 1e3, world["tof_offset_mm"], atol=1.5)
    with pytest.raises(ScenarioError, match="estimator.calibration"):
        load_scenario(data="estimator: {calibration: exact}")
    with pytest.raises(ScenarioError, match=r"estimator\.tof_offset_mm"):
        load_scenario(data="estimator: {tof_offset_mm: [1.0, 2.0]}")


def test_emulate_simulates_the_world_that_the_seed_draws():
    """`drake-hand emulate --seed N` builds the emulator's physics from trial N's world draw
    (before, it ignored `world:` and simulated the nominal world)."""
    import subprocess
    import sys

    from drake_hand.scenario import scenario_file
    from drake_hand.station.world import sample_world

    path = scenario_file("realistic.yaml")
    out = subprocess.run([sys.executable, "-m", "drake_hand.cli", "emulate", "--scenario",
                          str(path), "--seed", "2", "--duration", "0.3"], capture_output=True,
                         text=True, timeout=120, check=True).stdout
    drawn = sample_world(load_scenario(path).world, 2)
    line = next(t for t in out.splitlines() if t.startswith("world of trial seed 2:"))
    assert f"table_friction {round(drawn['table_friction'], 3)}" in line
    assert f"tof_cone_half_angle_deg {round(drawn['tof_cone_half_angle_deg'], 3)}" in line


def test_encoder_offsets_per_joint_and_bad_input():
    """world.encoder_offset_deg draws one zero error per joint from its own stream (the other
    fields' draws unchanged); encoders.offset_deg takes six bounded values."""
    base = load_scenario("diagrams/realistic.yaml")
    s = load_scenario("diagrams/realistic_encoders.yaml")
    w = sample_world(s.world, 10003)
    offsets = w.pop("encoder_offset_deg")
    assert w == sample_world(base.world, 10003)  # the same world, plus the zero errors
    assert len(offsets) == 6 and len(set(offsets)) == 6
    assert all(-1.0 <= v <= 1.0 for v in offsets)
    assert station_scenario(s, sample_world(s.world, 10003)).encoders.offset_deg == offsets
    assert not s.encoders.offset_deg  # the models' scenario: encoders read true
    assert sample_world(load_scenario(data="world: {encoder_offset_deg: 0.5}").world, 1)[
        "encoder_offset_deg"] == [0.5] * 6
    for text, field in (("encoders: {offset_deg: [1.0, 2.0]}", r"encoders\.offset_deg"),
                        ("encoders: {offset_deg: [0, 0, 0, 0, 0, 12.0]}", r"encoders\.offset_deg"),
                        ("world: {encoder_offset_deg: [-11.0, 1.0]}", r"world\.encoder_offset_deg")):
        with pytest.raises(ScenarioError, match=field):
            load_scenario(data=text)


def test_encoder_offsets_reach_the_measured_joints(scenario, harness_factory):
    """The station's joint encoders read each true angle plus its zero error (then quantized to
    the 12-bit count), the motors' encoders none; so does the emulated board's report."""
    from drake_hand.emulation.board_emulator import angles_to_counts
    from drake_hand.emulation.sim_physics import SimulatedHandPhysics
    from drake_hand.hand.plant import MOTOR_NAMES
    from drake_hand.sensing.encoders import quantize_angle

    offsets = [1.0, -0.5, 0.3, -1.0, 0.8, 0.0]
    scenario.encoders.offset_deg = offsets
    cpr = 2 ** scenario.encoders.bits
    h = harness_factory(scenario)
    np.testing.assert_allclose(h.out("hand.joint_position_measured"),
                               quantize_angle(h.q() + np.deg2rad(offsets), cpr), atol=1e-12)
    assert np.max(np.abs(h.out("hand.joint_position_measured"))) > np.deg2rad(0.9)
    h.command(motor=[0.6, 0.6], brakes=np.zeros(6))
    h.advance(1.5)  # nearly settled: the last 30 Hz sample is within a count or two
    error_deg = np.rad2deg(h.out("hand.joint_position_measured") - h.q())
    assert np.max(h.q()) > 0.2
    np.testing.assert_allclose(error_deg, offsets, atol=0.2)
    pc = h.sim.plant_context()
    motors = [h.sim.plant.GetJointByName(n).get_angle(pc) for n in MOTOR_NAMES]
    np.testing.assert_allclose(h.out("hand.motor_position_measured"), motors,
                               atol=2 * np.pi / scenario.servo.counts_per_revolution)
    physics = SimulatedHandPhysics(scenario)
    q = physics.joint_angles()
    counts = physics.board_physics(0.0, np.zeros(6)).encoder_counts
    cfg = physics.cfg
    assert tuple(counts) == tuple(angles_to_counts(q + np.deg2rad(offsets),
                                                   cfg.encoder_zero_offsets,
                                                   cfg.encoder_directions))
    assert tuple(counts) != tuple(angles_to_counts(q, cfg.encoder_zero_offsets,
                                                   cfg.encoder_directions))
