"""`drake-hand bench pf`: particle-filter timing on realistic data (the preset grasp).

Measurements are generated with the same ray caster and VL6180X model as the station's ToF
system (`GraspData`), at the preset grasp with the object at its initial pose; the hand makes
a small periodic motion so that the motion model really simulates (held still, it is skipped).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer

from drake_hand.cli_util import load_scenario_or_exit, machine_info, write_json


class GraspData:
    """Noise-model readings (8, mm) of the full scene at joints q6 and object pose (x, y, th)."""

    def __init__(self, scenario):
        from drake_hand.sensing.beams import BeamGeometry
        from drake_hand.station.plant import make_hand_plant

        self.scenario = scenario
        plant, sg, h, self._diagram = make_hand_plant(scenario)
        self.plant, self.h = plant, h
        self.ctx = plant.CreateDefaultContext()
        self.beams = BeamGeometry.from_plant(plant, sg, h)

    def true_mm(self, q6, pose) -> np.ndarray:
        from drake_hand.sensing.beams import cast_beams
        from drake_hand.station.plant import object_pose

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
        from drake_hand.sensing.vl6180x import readings_from_distances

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
    from drake_hand.control.grasp import preset_grasp
    from drake_hand.estimation.particle_filter import ParticleFilterEstimator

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
    sensor_ms, step_ms, motion_ms = [], [], []
    for k in range(1, steps + 1):
        rng_k = np.random.default_rng([1, k])
        t0 = time.perf_counter()
        est.sensor_update(s, qs[k], zs[k], rng_k)
        t1 = time.perf_counter()
        s_new = est.step(s, qs[k], zs[k])
        t2 = time.perf_counter()
        est._motion.displacement(qs[k - 1], qs[k], s.mean, est.period)
        t3 = time.perf_counter()
        s = s_new
        sensor_ms.append((t1 - t0) * 1e3)
        step_ms.append((t2 - t1) * 1e3)
        motion_ms.append((t3 - t2) * 1e3)
    err = float(np.linalg.norm(s.mean[:2] - pose[:2]) * 1e3)
    sens, full, mot = _stats(sensor_ms), _stats(step_ms), _stats(motion_ms)
    out = {
        "particles": int(particles), "steps": int(steps),
        "sensor_update_ms_median": sens["median"], "sensor_update_ms_p95": sens["p95"],
        "step_ms_median": full["median"], "step_ms_p95": full["p95"],
        "motion_model_ms_median": mot["median"], "motion_model_ms_p95": mot["p95"],
        "rate_hz_median": 1e3 / full["median"],
        "final_error_mm": err, "resamples": int(s.resamples),
    }
    echo(f"{particles:6d} particles: sensor update + resample {sens['median']:.3f} ms median "
         f"({sens['p95']:.3f} p95), full step {full['median']:.3f} ms ({full['p95']:.3f} p95; "
         f"motion model {mot['median']:.3f} ms) -> {out['rate_hz_median']:.0f} Hz; "
         f"final error {err:.2f} mm")
    return out


def register(app: typer.Typer, bench_app: typer.Typer) -> None:
    @bench_app.command("pf")
    def pf(
        particles: int = typer.Option(1000, help="Number of particles."),
        steps: int = typer.Option(300, help="Filter steps to time."),
        json: Optional[Path] = typer.Option(None, "--json", help="Write the results here."),
        large: int = typer.Option(10000, help="Also time this many particles (0: skip)."),
        scenario: Optional[Path] = typer.Option(None, help="Scenario YAML."),
    ):
        """Times the particle filter's sensor update and full step at the preset grasp."""
        sc = load_scenario_or_exit(scenario)
        res = bench_pf(sc, particles, steps, echo=typer.echo)
        res["targets"] = {"sensor_update_ms": 1.0, "step_ms": 33.0, "large_rate_hz": 30.0}
        if large:
            big = bench_pf(load_scenario_or_exit(scenario), large, max(20, steps // 5),
                           echo=typer.echo)
            res["large"] = big
            res["large_particles"] = large
            res["large_rate_hz"] = big["rate_hz_median"]
        res["machine"] = machine_info()
        write_json(json, res)
