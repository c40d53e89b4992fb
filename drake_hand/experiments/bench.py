"""The benchmarks behind `drake-hand bench`: the particle filter's update times on realistic
data (`bench_pf`) and one hybrid-MPPI decision from a mid-task grasp with the rollouts'
fidelity against the station (`bench_mppi`). Each returns the dict that the CLI writes as JSON.

`bench_pf`'s measurements are generated with the same ray caster and VL6180X model as the
station's ToF system (`GraspData`), at the preset grasp with the object at its initial pose; the
hand makes a small periodic motion so that the motion model really simulates. Each step is
also timed with the dense kernels the filter had before its speed-ups
(`experiments/pf_reference.py`), interleaved in the same run, so the speed-up is a ratio that a
shared machine's load affects equally.
"""

from __future__ import annotations

import os
import time

import numpy as np

from drake_hand.control.controller import HybridMPPIController
from drake_hand.control.rollout import BRAKE_CONFIGS, RolloutEngine
from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.machine import machine_info
from drake_hand.experiments.pf_reference import sensor_update_dense
from drake_hand.experiments.wiring import held_station, mid_task_state
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.plant import make_hand_plant, object_pose
from drake_hand.sensing.beams import BeamGeometry, cast_beams
from drake_hand.sensing.vl6180x import readings_from_distances


class GraspData:
    """Noise-model readings (8, mm) of the full scene at joints q6 and object pose (x, y, th)."""

    def __init__(self, scenario):
        self.scenario = scenario
        plant, sg, h, self._diagram = make_hand_plant(scenario)
        self.plant, self.h = plant, h
        self.ctx = plant.CreateDefaultContext()
        self.beams = BeamGeometry.from_plant(plant, sg, h)

    def true_mm(self, q6, pose) -> np.ndarray:
        p, ctx, h = self.plant, self.ctx, self.h
        for j, v in zip(h.joints, q6):
            j.set_angle(ctx, float(v))
        p.SetFreeBodyPose(ctx, h.object_body, object_pose(self.scenario, pose[:2], pose[2]))
        o, d = self.beams.rays_from_plant(p, ctx)
        R, pos = self.beams.target_poses_from_plant(p, ctx)
        t, _ = cast_beams(o, d, self.beams.targets, R, pos, self.beams.sensor_groups,
                          np.deg2rad(self.scenario.tof.cone_half_angle_deg),
                          self.scenario.tof.cone_rays)
        return t * 1000.0

    def readings(self, q6, pose, rng) -> np.ndarray:
        c = self.scenario.tof
        z, _ = readings_from_distances(
            self.true_mm(q6, pose), rng, noise_std_mm=c.noise_std_mm,
            glitch_probability=c.glitch_probability, min_range_mm=c.min_range_mm,
            max_range_mm=c.max_range_mm, no_target_beyond_mm=c.no_target_beyond_mm,
            mode=c.mode, d_tact_max_mm=c.d_tact_max_mm)
        return z


def _stats(ms) -> dict:
    ms = np.asarray(ms)
    return {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95)),
            "mean": float(ms.mean())}


def bench_pf(scenario, particles: int = 1000, steps: int = 300, echo=print) -> dict:
    """Times the sensor update (+ resampling) and the full step; returns the JSON dict."""
    scenario.estimator.num_particles = int(particles)
    est = ParticleFilterEstimator(scenario)
    data = GraspData(scenario)
    q0 = preset_grasp(scenario)
    pose = np.array(list(scenario.object.initial_xy) + [scenario.object.initial_theta])
    rng = np.random.default_rng(0)
    # Joint trajectory: the grasp plus a +-0.03 rad (0.67 s period) oscillation of the flexed joints.
    qs = [q0 + 0.03 * np.sin(2 * np.pi * k / 20.0) * (q0 > 0.1) for k in range(steps + 1)]
    zs = [data.readings(q, pose, rng) for q in qs]
    s = est.initial_state()
    s = est.step(s, qs[0], zs[0])
    sensor_ms, step_ms, motion_ms, ref_ms, ref_step_ms, dev = [], [], [], [], [], []
    load_before = os.getloadavg()
    for k in range(1, steps + 1):
        t0 = time.perf_counter()
        fast = est.sensor_update(s, qs[k], zs[k], np.random.default_rng([1, k]))
        t1 = time.perf_counter()
        s_new = est.step(s, qs[k], zs[k])
        t2 = time.perf_counter()
        est._motion.displacement(qs[k - 1], qs[k], s.mean, est.period)
        t3 = time.perf_counter()
        # The dense kernels of before the speed-ups, interleaved (same state, same stream).
        old = sensor_update_dense(est, s, qs[k], zs[k], np.random.default_rng([1, k]))
        t4 = time.perf_counter()
        moved, _, _ = est.predict(s, qs[k], np.random.default_rng([est._cfg.seed, s.step + 1]))
        sensor_update_dense(est, s, qs[k], zs[k], np.random.default_rng([1, k]), particles=moved)
        t5 = time.perf_counter()
        dev.append(max(float(np.max(np.abs(fast.particles - old.particles))),
                       float(np.max(np.abs(fast.mean - old.mean)))))
        s = s_new
        sensor_ms.append((t1 - t0) * 1e3)
        step_ms.append((t2 - t1) * 1e3)
        motion_ms.append((t3 - t2) * 1e3)
        ref_ms.append((t4 - t3) * 1e3)
        ref_step_ms.append((t5 - t4) * 1e3)
    err = float(np.linalg.norm(s.mean[:2] - pose[:2]) * 1e3)
    sens, full, mot = _stats(sensor_ms), _stats(step_ms), _stats(motion_ms)
    ref, ref_full = _stats(ref_ms), _stats(ref_step_ms)
    out = {
        "particles": int(particles), "steps": int(steps),
        "sensor_update_ms_median": sens["median"], "sensor_update_ms_p95": sens["p95"],
        "step_ms_median": full["median"], "step_ms_p95": full["p95"],
        "motion_model_ms_median": mot["median"], "motion_model_ms_p95": mot["p95"],
        "rate_hz_median": 1e3 / full["median"],
        "final_error_mm": err, "resamples": int(s.resamples),
        "reference_sensor_update_ms_median": ref["median"],
        "reference_step_ms_median": ref_full["median"],
        "sensor_update_speedup": ref["median"] / sens["median"],
        "step_speedup": ref_full["median"] / full["median"],
        "max_deviation_from_reference": float(max(dev)),
        "load_average_1min": [float(load_before[0]), float(os.getloadavg()[0])],
    }
    echo(f"{particles:6d} particles: sensor update + resample {sens['median']:.3f} ms median "
         f"({sens['p95']:.3f} p95), full step {full['median']:.3f} ms ({full['p95']:.3f} p95; "
         f"motion model {mot['median']:.3f} ms) -> {out['rate_hz_median']:.0f} Hz; "
         f"final error {err:.2f} mm; vs the dense reference (same run): sensor update "
         f"x{out['sensor_update_speedup']:.2f}, full step x{out['step_speedup']:.2f} "
         f"(max deviation {out['max_deviation_from_reference']:.1e}; load "
         f"{load_before[0]:.2f})")
    return out


def rollout_fidelity(scenario, rollouts, start, actions_and_configs, period=None):
    """Predicted vs station object displacement over one control period for the same start
    state and action; returns a list of dicts (mm)."""
    period = period or 1.0 / scenario.controller.rate_hz
    q, m, obj = start
    n = max(1, int(round(period / scenario.controller.horizon_step)))
    out = []
    for k, dm in actions_and_configs:
        x0 = rollouts.start_state(q, m, obj)
        acts = np.tile(m + np.asarray(dm), (n, 1))[None]
        _, xy = rollouts.run(x0, np.array([k]), acts)
        pred = (xy[0, -1] - obj[:2]) * 1e3
        st = _station_step(scenario, start, m + np.asarray(dm), BRAKE_CONFIGS[k], period)
        true = (st[:2] - obj[:2]) * 1e3
        out.append({"config": int(k), "dmotor": list(map(float, dm)),
                    "station_dxy_mm": true.tolist(), "rollout_dxy_mm": pred.tolist(),
                    "error_mm": float(np.linalg.norm(pred - true))})
    return out


def _station_step(scenario, start, motor, brakes, duration):
    sim, st = held_station(scenario, start, motor, brakes, duration)
    return np.array(st.GetOutputPort("sim.object_pose").Eval(sim.station_context()))


def bench_mppi(scenario, repeats: int = 5, workers: int | None = None) -> dict:
    start = mid_task_state(scenario)
    pool = RolloutEngine(scenario, workers=workers)
    fid = rollout_fidelity(scenario, pool, start,
                           [(4, (0.1, 0.0)), (4, (0.0, 0.1)), (0, (0.1, -0.05)),
                            (8, (-0.05, 0.1))])
    ctrl = HybridMPPIController(scenario, rollouts=pool, skip_approach=True)
    ctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("joint_position_measured").FixValue(ctx, start[0])
    ctrl.GetInputPort("motor_position_measured").FixValue(ctx, start[1])
    ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, start[2])
    state = ctx.get_mutable_state()
    ms = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        ctrl._update(ctx, state)  # one decision (the periodic unrestricted update)
        ms.append((time.perf_counter() - t0) * 1e3)
    ms = ms[1:]  # the first call warms up the workers
    diag = ctrl.GetOutputPort("diagnostics").Eval(ctx)
    return {
        "decision_ms_median": float(np.median(ms)),
        "decision_ms_p95": float(np.percentile(ms, 95)),
        "decision_ms_all": ms,
        "controller_reported_ms_last": float(diag.decision_ms),
        "samples": scenario.controller.samples,
        "horizon": scenario.controller.horizon,
        "horizon_step_s": scenario.controller.horizon_step,
        "rollout_time_step_s": pool.time_step,
        "plant_steps_per_rollout": pool.substeps * scenario.controller.horizon,
        "rollouts_per_decision": scenario.controller.samples // 9 * 9 + 1,  # + the chosen average
        "workers": pool.workers,
        "start_state": {"q": start[0].tolist(), "motors": start[1].tolist(),
                        "object": start[2].tolist()},
        "rollout_vs_station": fid,
        "rollout_displacement_error_mm_median": float(np.median([f["error_mm"] for f in fid])),
        "rollout_displacement_error_mm_max": float(np.max([f["error_mm"] for f in fid])),
        "machine": machine_info(),
    }
