"""The simulated ToF sensors against closed-form answers, and the VL6180X reading model."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_hand.hand.plant import add_hand_plant, object_pose
from drake_hand.sensing.beams import BeamGeometry
from drake_hand.sensing.tof_system import ToFSensorSystem
from drake_hand.sensing.vl6180x import (
    STATUS_NO_TARGET,
    STATUS_UNDERFLOW,
    readings_from_distances,
    tactile_truncate,
)


def _sensor_at(scenario, object_xy):
    """The ToF system and a context with the hand at zero and the object at object_xy."""
    b = DiagramBuilder()
    plant, sg, handles = add_hand_plant(b, scenario)
    tof = b.AddSystem(ToFSensorSystem(BeamGeometry.from_plant(plant, sg, handles), scenario.tof))
    b.Connect(sg.get_query_output_port(), tof.get_input_port(0))
    d = b.Build()
    ctx = d.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetFreeBodyPose(pc, handles.object_body, object_pose(scenario, object_xy))
    tctx = tof.GetMyContextFromRoot(ctx)
    query = tof.get_input_port(0).Eval(tctx)
    return tof, query, handles, plant, pc


def _beam(plant, pc, frame):
    X = frame.CalcPoseInWorld(pc)
    return X.translation(), X.rotation().matrix()[:, 2]


@pytest.mark.parametrize("distance", [0.06, 0.09, 0.15])
def test_sensor_facing_the_cylinder_reads_the_analytic_distance(scenario, distance):
    # Find beam 1 of the left finger at the zero pose, place the cylinder's axis on that beam.
    tof, query, handles, plant, pc = _sensor_at(scenario, [0.0, 0.4])
    o, d = _beam(plant, pc, handles.tof_frames[1])
    R = scenario.object.shape.radius
    xy = o[:2] + d[:2] / np.linalg.norm(d[:2]) * distance
    tof, query, handles, plant, pc = _sensor_at(scenario, xy)
    t, *_ = tof.true_distances(query)
    assert t[1] == pytest.approx(distance - R, abs=1e-9)


def test_offset_beam_hits_the_cylinder_at_the_chord_distance(scenario):
    tof, query, handles, plant, pc = _sensor_at(scenario, [0.0, 0.4])
    o, d = _beam(plant, pc, handles.tof_frames[1])
    d2 = d[:2] / np.linalg.norm(d[:2])
    n = np.array([-d2[1], d2[0]])
    R, L, off = scenario.object.shape.radius, 0.1, 0.025
    tof, query, *_ = _sensor_at(scenario, o[:2] + d2 * L + n * off)
    t, *_ = tof.true_distances(query)
    assert t[1] == pytest.approx(L - np.sqrt(R * R - off * off), abs=1e-9)


def test_nothing_in_range_reads_255(scenario):
    tof, query, *_ = _sensor_at(scenario, [0.0, 0.4])
    t, *_ = tof.true_distances(query)
    z, status = readings_from_distances(
        t * 1000, np.random.default_rng(0), noise_std_mm=0, glitch_probability=0,
        min_range_mm=10, max_range_mm=255, no_target_beyond_mm=200)
    # At the zero pose the left beams point into free space (the right finger is far away).
    assert np.all(z[:2] == 255) and np.all(status[:2] == STATUS_NO_TARGET)


def test_reading_model_limits_and_tactile_truncation():
    rng = np.random.default_rng(0)
    d = np.array([5.0, 9.9, 10.0, 15.0, 120.0, np.inf, 230.0])
    z, status = readings_from_distances(d, rng, noise_std_mm=0, glitch_probability=0,
                                        min_range_mm=10, max_range_mm=255,
                                        no_target_beyond_mm=200)
    np.testing.assert_array_equal(z, [10, 10, 10, 15, 120, 255, 255])
    assert status[0] == STATUS_UNDERFLOW and status[1] == STATUS_UNDERFLOW
    assert status[5] == STATUS_NO_TARGET and status[6] == STATUS_NO_TARGET
    zt, _ = readings_from_distances(d, rng, noise_std_mm=0, glitch_probability=0,
                                    min_range_mm=10, max_range_mm=255,
                                    no_target_beyond_mm=200, mode="tactile",
                                    d_tact_max_mm=18)
    np.testing.assert_array_equal(zt, [10, 10, 10, 15, 18, 18, 18])
    np.testing.assert_array_equal(tactile_truncate(np.array([3.0, 18.0, 40.0]), 18), [3, 18, 18])


def test_noise_and_glitches_are_statistically_as_configured():
    rng = np.random.default_rng(1)
    d = np.full(20000, 60.0)
    z, _ = readings_from_distances(d, rng, noise_std_mm=2.0, glitch_probability=0.0,
                                   min_range_mm=10, max_range_mm=255, no_target_beyond_mm=200)
    assert np.mean(z) == pytest.approx(60.0, abs=0.1)
    assert np.std(z) == pytest.approx(np.sqrt(4 + 1 / 12), rel=0.05)  # + rounding to mm
    z, _ = readings_from_distances(d, rng, noise_std_mm=0.0, glitch_probability=0.1,
                                   min_range_mm=10, max_range_mm=255, no_target_beyond_mm=200)
    assert np.mean(z != 60) == pytest.approx(0.1 * (1 - 1 / 256), abs=0.01)


def test_conic_field_of_view_returns_the_nearest_hit_in_the_cone(scenario):
    tof, query, handles, plant, pc = _sensor_at(scenario, [0.0, 0.4])
    o, d = _beam(plant, pc, handles.tof_frames[1])
    d2 = d[:2] / np.linalg.norm(d[:2])
    n = np.array([-d2[1], d2[0]])
    R, L = scenario.object.shape.radius, 0.08
    off = R + 0.004  # the axis misses the cylinder by 4 mm
    xy = o[:2] + d2 * L + n * off
    tof, query, *_ = _sensor_at(scenario, xy)
    assert not np.isfinite(tof.true_distances(query)[0][1])
    scenario.tof.cone_half_angle_deg = 6.0  # 8.4 mm wide at 80 mm
    scenario.tof.cone_rays = 19
    tof_cone, query, *_ = _sensor_at(scenario, xy)
    t, o_all, d_hit = tof_cone.true_distances(query)
    assert np.isfinite(t[1])
    # Nearest hit among the cone's rays: no ray of the cone hits closer.
    from drake_hand.geometry.raycast import cone_directions, ray_cylinder
    dirs = cone_directions(d, np.deg2rad(6.0), 19)
    p = np.array([xy[0], xy[1], 0.07])
    ts = ray_cylinder(o[None], dirs, np.eye(3)[None], p[None], R, 0.14)
    assert t[1] == pytest.approx(np.min(ts), abs=1e-12)
    assert t[1] > L - R  # grazing hit: farther than a head-on one


def test_a_beam_never_hits_its_own_fingertip_cover(scenario):
    tof, query, handles, plant, pc = _sensor_at(scenario, [0.0, 0.4])
    t, *_ = tof.true_distances(query)
    # Modules sit 15 mm inside the 30 mm cover: a self-hit would read about 15 mm.
    assert np.all(t[np.isfinite(t)] > 0.02)
