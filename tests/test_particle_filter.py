"""The particle-filter estimator (drake_hand/estimation/particle_filter.py, motion_model.py).

Measured while writing these (3 seeds, station + scripted approach, 6 s, ToF noise on):
  proximity, penetration rejection on/off: mean error 1.19 / 1.16 mm, max 4.7 / 5.3 mm;
  tactile,   penetration rejection on/off: mean error 3.68 / 5.42 mm, final 4.4 / 7.4 mm.
  Roughening after resampling (0.1 mm) changed nothing measurable (the motion noise is applied
  at every update), so it is off by default.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_hand.estimation.particle_filter import (
    ParticleFilterEstimator,
    make_estimator,
)
from drake_hand.experiments.bench import GraspData
from drake_hand.experiments.wiring import add_estimator
from drake_hand.hand.grasp import preset_grasp
from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.scripted import add_schedule, approach_schedule
from drake_hand.station.station import MakeHandStation

TRUTH = np.array([-0.045, 0.045, 0.0])  # the paper's initial pose


@pytest.fixture(scope="module")
def grasp():
    s = load_scenario()  # ToF noise and glitches on
    return s, GraspData(s), preset_grasp(s)


def _run_hold(est, data, q, steps, rng, corrupt=None, z_seq=None):
    s = est.initial_state()
    zs = []
    for k in range(steps):
        z = data.readings(q, TRUTH, rng) if z_seq is None else z_seq[k]
        zs.append(z)
        if corrupt is not None:
            z = corrupt(z.copy(), rng)
        s = est.step(s, q, z)
    return s, zs


def test_ports_and_names():
    s = load_scenario()
    est = make_estimator(s)
    assert est.get_name() == "estimator"
    for name in ("joint_position_measured", "tof_range_measured",
                 "predicted_object_displacement", "object_pose_true", "sample_time"):
        assert est.HasInputPort(name)
    sizes = {"object_pose_estimated": 3, "object_pose_covariance": 9, "rejected_readings": 1,
             "effective_sample_size": 1}
    for name, n in sizes.items():
        assert est.GetOutputPort(name).size() == n
    ctx = est.CreateDefaultContext()
    est.GetInputPort("joint_position_measured").FixValue(ctx, np.zeros(6))
    est.GetInputPort("tof_range_measured").FixValue(ctx, np.full(8, 255.0))
    sim = Simulator(est, ctx)
    sim.Initialize()
    P = est.GetOutputPort("particles").Eval(ctx)
    assert P.shape == (1000, 2)
    np.testing.assert_allclose(P.mean(axis=0), TRUTH[:2], atol=1e-3)


def test_a_sample_is_weighed_once(grasp):
    """With `sample_time` connected (the hand's board report time), an update whose readings
    carry the sample time of the last update is skipped and counted; a new sample is used. On
    the hand the driver's statuses are not in step with the board's reports, so without this
    a report read twice would be weighed twice. Unconnected (simulation), every update runs."""
    s, data, q = grasp
    est = ParticleFilterEstimator(s)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("joint_position_measured").FixValue(ctx, q)
    est.GetInputPort("tof_range_measured").FixValue(ctx, data.readings(q, TRUTH,
                                                                       np.random.default_rng(0)))
    sample = est.GetInputPort("sample_time").FixValue(ctx, [100.0])
    sim = Simulator(est, ctx)
    sim.Initialize()
    period = est.period
    sim.AdvanceTo(4.5 * period)  # updates at 1 ms + k periods: the first uses sample 100.0
    st = est.get_state(ctx)
    assert (st.step, st.repeated_samples, st.sample_time) == (1, 4, 100.0)
    sample.GetMutableData().set_value(np.array([100.0 + 0.1 * period]))  # jitter: the same
    sim.AdvanceTo(5.5 * period)
    assert (est.get_state(ctx).step, est.get_state(ctx).repeated_samples) == (1, 5)
    sample.GetMutableData().set_value(np.array([100.0 + period]))  # the next report
    sim.AdvanceTo(6.5 * period)
    assert (est.get_state(ctx).step, est.get_state(ctx).repeated_samples) == (2, 5)
    free = ParticleFilterEstimator(s)  # not connected: every update runs
    fctx = free.CreateDefaultContext()
    free.GetInputPort("joint_position_measured").FixValue(fctx, q)
    free.GetInputPort("tof_range_measured").FixValue(fctx, np.full(8, 255.0))
    fsim = Simulator(free, fctx)
    fsim.Initialize()
    fsim.AdvanceTo(4.5 * period)
    assert (free.get_state(fctx).step, free.get_state(fctx).repeated_samples) == (5, 0)


def test_the_hand_feeds_the_filter_its_board_report_times():
    """The hardware station's `hw.board_report_time` reaches the estimator's `sample_time`;
    the simulated station has no such port and leaves it unconnected."""
    from drake_hand.experiments.trial import build_trial_diagram
    from pydrake.lcm import DrakeLcm

    s = load_scenario()
    s.controller.rollout_processes = 1
    for hardware, connected in ((False, False), (True, True)):
        kw = dict(hardware=True, lcm=DrakeLcm("memq://")) if hardware else {}
        parts = build_trial_diagram(s, **kw)
        ctx = parts.diagram.CreateDefaultContext()
        port = parts.estimator.GetInputPort("sample_time")
        assert port.HasValue(parts.estimator.GetMyContextFromRoot(ctx)) == connected


def test_converges_at_preset_grasp_station():
    """Station + scripted approach to the preset grasp, ToF noise on, 10 mm initial spread:
    the estimate ends within 2 mm of the ground truth while the hand holds the cylinder."""
    s = load_scenario()
    s.estimator.initial_std = [0.01, 0.01, 0.05]
    b = DiagramBuilder()
    station = b.AddSystem(MakeHandStation(s))
    add_schedule(b, station, *approach_schedule(s))
    est = add_estimator(b, s, station)
    sim = StationSimulator(b.Build(), s)
    sim.initialize()
    errors = []

    def check(t):
        if t > 4.5:  # grasp complete at 3.2 s; held afterwards
            e = est.GetOutputPort("object_pose_estimated").Eval(
                est.GetMyContextFromRoot(sim.context))
            true = station.GetOutputPort("sim.object_pose").Eval(sim.station_context())
            errors.append(np.linalg.norm(e[:2] - true[:2]))

    sim.advance_to(5.5, callback=check)
    assert np.mean(errors) < 0.002, np.mean(errors)
    assert np.max(errors) < 0.003


def test_converges_hold_from_offset(grasp):
    s, data, q = grasp
    s = load_scenario()
    s.estimator.initial_std = [0.01, 0.01, 0.05]
    est = ParticleFilterEstimator(s, initial_pose=[-0.040, 0.050, 0.0])  # 7 mm off
    st, _ = _run_hold(est, data, q, 60, np.random.default_rng(3))
    assert np.linalg.norm(st.mean[:2] - TRUTH[:2]) < 0.002


def test_fig2_tactile_spread_along_y_larger(grasp):
    """Paper Fig. 2: at the initial grasp, the tactile mode's spread along y (the fingers'
    direction) stays larger than the proximity mode's, on the same simulated data."""
    _, data, q = grasp
    rng = np.random.default_rng(7)
    z_seq = [data.readings(q, TRUTH, rng) for _ in range(60)]
    sd = {}
    for mode in ("proximity", "tactile"):
        s = load_scenario()
        s.estimator.sensing = mode
        est = ParticleFilterEstimator(s)
        st = est.initial_state()
        sds = []
        for k, z in enumerate(z_seq):
            st = est.step(st, q, z)
            if k >= 30:
                sds.append(np.sqrt(st.cov[1, 1]))
        sd[mode] = np.mean(sds)
    assert sd["tactile"] > 1.3 * sd["proximity"], sd


def test_glitching_beam_does_not_pull_estimate(grasp):
    s, data, q = grasp
    rng = np.random.default_rng(11)
    z_seq = [data.readings(q, TRUTH, rng) for _ in range(60)]
    est = ParticleFilterEstimator(load_scenario())
    clean, _ = _run_hold(est, data, q, 60, None, z_seq=z_seq)
    for beam in (1, 2, 5):  # beams that see the object at this grasp

        def corrupt(z, r, beam=beam):
            z[beam] = r.uniform(0.0, 255.0)
            return z

        glitched, _ = _run_hold(est, data, q, 60, np.random.default_rng(beam), corrupt=corrupt,
                                z_seq=z_seq)
        assert np.linalg.norm(glitched.mean[:2] - clean.mean[:2]) < 0.003, beam
        assert np.linalg.norm(glitched.mean[:2] - TRUTH[:2]) < 0.004, beam


def test_bad_readings_rejected_and_counted():
    s = load_scenario()
    s.estimator.num_particles = 200
    est = make_estimator(s)
    ctx = est.CreateDefaultContext()
    q = preset_grasp(s)
    z = np.array([np.nan, -5.0, 999.0, 100.0, 70.0, 18.0, 18.0, 40.0])
    est.GetInputPort("joint_position_measured").FixValue(ctx, q)
    est.GetInputPort("tof_range_measured").FixValue(ctx, z)
    sim = Simulator(est, ctx)
    sim.AdvanceTo(0.5)  # updates at 1 ms + k / 30 s: 15 of them
    rejected = est.GetOutputPort("rejected_readings").Eval(ctx)[0]
    assert rejected == 3 * 15
    pose = est.GetOutputPort("object_pose_estimated").Eval(ctx)
    assert np.all(np.isfinite(pose))
    # All beams bad, and NaN joints: still no crash, everything counted.
    est.GetInputPort("tof_range_measured").FixValue(ctx, np.full(8, np.nan))
    est.GetInputPort("joint_position_measured").FixValue(ctx, np.full(6, np.nan))
    sim.AdvanceTo(1.0)
    assert est.GetOutputPort("rejected_readings").Eval(ctx)[0] == 45 + 8 * 15
    assert np.all(np.isfinite(est.GetOutputPort("object_pose_estimated").Eval(ctx)))
    assert np.isfinite(est.GetOutputPort("effective_sample_size").Eval(ctx)[0])


def test_weights_vanish_reinitializes(grasp, caplog):
    s, data, q = grasp
    est = ParticleFilterEstimator(load_scenario())
    st = est.initial_state()
    # Every hypothesis already has zero weight: the update must start over, not crash.
    bad = dataclass_replace(st, log_w=np.full(est.N, -np.inf))
    with caplog.at_level(logging.WARNING, logger="drake_hand.estimation.particle_filter"):
        out = est.sensor_update(bad, q, data.readings(q, TRUTH, np.random.default_rng(0)),
                                np.random.default_rng(0))
    assert out.reinits == 1
    assert "re-initialising" in caplog.text
    np.testing.assert_allclose(out.particles.mean(axis=0), bad.mean[:2], atol=1.5e-3)
    assert np.all(np.isfinite(out.log_w))


def test_all_particles_penetrating_keeps_sensor_weights(grasp):
    s, data, q = grasp
    est = ParticleFilterEstimator(load_scenario())
    st = est.initial_state()
    # Every particle inside the left pad: rejecting them all would discard the whole set.
    pad = est._sensor.hand_view(q).pad_centers[0]
    rng = np.random.default_rng(3)
    bad = dataclass_replace(st, particles=pad + rng.normal(0, 1e-3, (est.N, 2)))
    out = est.sensor_update(bad, q, data.readings(q, TRUTH, np.random.default_rng(0)),
                            np.random.default_rng(0))
    assert out.reinits == 0
    assert out.penetrating == est.N
    assert np.all(np.isfinite(out.log_w))


def dataclass_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)


def test_fiducial_mode_ground_truth_plus_noise():
    s = load_scenario()
    s.estimator.sensing = "fiducial"
    s.estimator.state = "xytheta"
    est = make_estimator(s)
    ctx = est.CreateDefaultContext()
    truth = np.array([0.01, 0.05, 0.2])
    est.GetInputPort("object_pose_true").FixValue(ctx, truth)  # joints / ToF left unconnected
    sim = Simulator(est, ctx)
    sim.AdvanceTo(0.2)
    e = est.GetOutputPort("object_pose_estimated").Eval(ctx)
    sd = s.estimator.fiducial_noise_std
    assert np.linalg.norm(e[:2] - truth[:2]) < 5 * sd
    assert not np.allclose(e, truth)  # noisy
    assert abs(e[2] - truth[2]) < 0.1


def test_predicted_displacement_port_moves_particles():
    """With the hand open nothing is seen; a connected displacement moves the estimate by the
    displacement scaled from the control period (0.2 s) to the update period."""
    s = load_scenario()
    s.estimator.motion_noise_std = [1e-5, 1e-5, 0.0]
    est = make_estimator(s)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("joint_position_measured").FixValue(ctx, np.zeros(6))
    est.GetInputPort("tof_range_measured").FixValue(ctx, np.full(8, 255.0))
    est.GetInputPort("predicted_object_displacement").FixValue(ctx, [0.006, 0.0])
    sim = Simulator(est, ctx)
    sim.Initialize()
    x0 = est.GetOutputPort("object_pose_estimated").Eval(ctx)[0]
    sim.AdvanceTo(10 / 30)  # 10 updates of 0.006 * (1/30) / 0.2 = 1 mm
    x1 = est.GetOutputPort("object_pose_estimated").Eval(ctx)[0]
    assert x1 - x0 == pytest.approx(0.010, abs=1e-3)


def test_motion_model_follows_pushing_joints(grasp):
    """Own motion model: closing the left finger's middle joint pushes the object to +x."""
    s, _, q = grasp
    est = ParticleFilterEstimator(load_scenario())
    q1 = q.copy()
    q1[1] += 0.05
    d = est._motion.displacement(q, q1, TRUTH, est.period)
    assert np.linalg.norm(d[:2]) > 5e-4
    assert np.all(est._motion.displacement(q, q, TRUTH, est.period) == 0)  # held: no sim


def test_xytheta_state_runs(grasp):
    _, data, q = grasp
    s = load_scenario()
    s.estimator.state = "xytheta"
    est = ParticleFilterEstimator(s)
    st, _ = _run_hold(est, data, q, 20, np.random.default_rng(0))
    assert st.particles.shape == (1000, 3)
    assert np.linalg.norm(st.mean[:2] - TRUTH[:2]) < 0.003


@pytest.mark.parametrize("cone_deg", [0.0, 4.0])
def test_expected_readings_match_simulated_sensor(cone_deg):
    """z* at the true pose equals the simulated sensor's noise-free reading (same ray caster,
    same device model), for infinitesimal beams and for the conic field of view."""
    s = load_scenario()
    s.tof.noise_std_mm = 0.0
    s.tof.glitch_probability = 0.0
    s.tof.cone_half_angle_deg = cone_deg
    s.tof.cone_rays = 19
    data = GraspData(s)
    q = preset_grasp(s)
    est = ParticleFilterEstimator(s, cone_half_angle_deg=cone_deg, cone_rays=19)
    z_exp = est._sensor.expected_readings(TRUTH[None, :2], est._sensor.hand_view(q))[0]
    z_dev = data.readings(q, TRUTH, np.random.default_rng(0))  # integer-rounded
    np.testing.assert_allclose(z_exp, z_dev, atol=0.51)


@pytest.mark.parametrize("cone_deg", [0.0, 4.0])
def test_expected_readings_with_offsets_match_offset_sensor(cone_deg):
    """With `estimator.tof_offset_mm` (a calibration) set to the sensors' own offsets, z* at
    the true pose is the offset sensor's noise-free reading; without it, z* is off by them."""
    offsets = [2.5, -1.0, 3.0, -2.0, 1.5, -3.0, 0.5, 2.0]
    s = load_scenario()
    s.tof.noise_std_mm, s.tof.glitch_probability = 0.0, 0.0
    s.tof.cone_half_angle_deg, s.tof.cone_rays = cone_deg, 7
    s.tof.offset_mm = offsets
    q = preset_grasp(s)
    z_dev = GraspData(s).readings(q, TRUTH, np.random.default_rng(0))  # integer-rounded
    s.estimator.cone_half_angle_deg = cone_deg
    thin = ParticleFilterEstimator(s)
    s.estimator.tof_offset_mm = offsets
    calibrated = ParticleFilterEstimator(s)
    z_cal, z_thin = (e._sensor.expected_readings(TRUTH[None, :2], e._sensor.hand_view(q))[0]
                     for e in (calibrated, thin))
    seen = z_dev < 200  # beams with a target (far or none read the no-target value)
    assert seen.sum() >= 4
    np.testing.assert_allclose(z_cal[seen], z_dev[seen], atol=0.51)
    np.testing.assert_allclose((z_cal - z_thin)[seen], np.asarray(offsets)[seen], atol=1e-9)
