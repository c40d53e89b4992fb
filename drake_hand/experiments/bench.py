"""The benchmarks behind `drake-hand bench`: the particle filter's update times on realistic
data (`bench_pf`) and one hybrid-MPPI decision from a mid-task grasp with the rollouts'
fidelity against the station (`bench_mppi`). Each returns the dict that the CLI writes as JSON.

`bench_mppi` times the scenario's design and today's (`diagrams/previous_controller.yaml`
applied on top, the baseline) in the same invocation, decision by decision, so that their
ratio means something on a shared machine; see its docstring.

`bench_pf`'s measurements are generated with the same ray caster and VL6180X model as the
station's ToF system (`GraspData`), at the preset grasp with the object at its initial pose; the
hand makes a small periodic motion so that the motion model really simulates. Each step is
also timed with the dense kernels the filter had before its speed-ups
(`experiments/pf_reference.py`), interleaved in the same run, so the speed-up is a ratio that a
shared machine's load affects equally.
"""

from __future__ import annotations

import copy
import os
import time

import numpy as np

from drake_hand.control.controller import HybridMPPIController
from drake_hand.control.mppi import MPPIParams
from drake_hand.control.rollout import BRAKE_CONFIGS, RolloutEngine
from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.machine import (SLOW_PROBE_RATIO, cpu_steal_jiffies, machine_info,
                                             speed_probe_ms)
from drake_hand.experiments.pf_reference import sensor_update_dense
from drake_hand.experiments.wiring import held_station, mid_task_state
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.plant import make_hand_plant, object_pose
from drake_hand.sensing.beams import BeamGeometry, cast_beams
from drake_hand.scenario import scenario_file, with_overrides
from drake_hand.sensing.vl6180x import readings_from_distances


class GraspData:
    """Noise-model readings (8, mm) of the full scene at joints q6 and object pose (x, y, th),
    with the scenario's per-sensor `tof.offset_mm` added to the distances and its
    `tof.mount_error_deg` turning the beams, as the simulated sensor (`ToFSensorSystem`)
    does."""

    def __init__(self, scenario):
        self.scenario = scenario
        plant, sg, h, self._diagram = make_hand_plant(scenario)
        self.plant, self.h = plant, h
        self.ctx = plant.CreateDefaultContext()
        self.beams = BeamGeometry.from_plant(plant, sg, h).with_mount_errors(
            scenario.tof.mount_error_deg)  # as ToFSensorSystem mounts them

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
        offset_mm = np.asarray(c.offset_mm, float) if c.offset_mm else 0.0
        z, _ = readings_from_distances(
            self.true_mm(q6, pose) + offset_mm, rng, noise_std_mm=c.noise_std_mm,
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


# ----------------------------------------------------------------------------- bench mppi
# Held actions for the fidelity check: (configuration, motor offsets in rad from the start's
# motors), the pushes, squeezes, releases and rolls that MPPI samples.
FIDELITY_ACTIONS = ((0, (0.1, -0.05)), (0, (0.15, 0.0)), (4, (0.1, 0.0)), (4, (0.0, 0.1)),
                    (8, (-0.05, 0.1)), (2, (0.1, 0.1)), (6, (0.05, -0.1)), (1, (-0.1, -0.1)))
START_XS = (-0.03, 0.0, 0.03)  # m, object x of the mid-task start grasps (y = 45 mm)
PREVIOUS_SPLIT = "previous_split"  # bench_mppi's variant: part 0 in this process, one helper
# The wedged object (docs/hand_design.md, "Servo current and the estimator's motion model": at
# 0.15 A a push near the stall position that friction holds; the rollouts predicted 8 mm where
# the station moved 0.1 mm). The original state was not kept; this is a reconstruction: at
# 0.15 A, the grasp at x = 35 mm pressed toward the palm, configuration 3 and the left motor
# 0.3 rad ahead, which the station holds to about 0.4 mm over 0.2 s.
WEDGED = {"current_limit": 0.15, "xy": (0.035, 0.040), "squeeze": 0.005,
          "action": (3, (0.3, 0.0))}


def baseline_scenario(scenario):
    """Today's design: `diagrams/previous_controller.yaml` on top of `scenario`."""
    return with_overrides(scenario, scenario_file("previous_controller.yaml"))


def rollout_fidelity(scenario, engine, start, actions, station_cache=None, period=None):
    """Predicted vs station object displacement for held actions from `start`
    (q6, motors, object x y theta): over one control period and over the whole lookahead.
    Returns one dict per (configuration, motor offset) in `actions`, lengths in mm.
    `station_cache` (a dict) reuses station runs across rollout models of the same scenario."""
    c = scenario.controller
    period = period or 1.0 / c.rate_hz
    lookahead = c.horizon * c.horizon_step
    n_period = max(1, int(round(period / c.horizon_step)))
    q, m, obj = start
    out = []
    for k, dm in actions:
        target = np.asarray(m) + np.asarray(dm, float)
        x0 = engine.start_state(q, m, obj)
        _, xy = engine.run_local(x0, np.array([k]), np.tile(target, (c.horizon, 1))[None])
        pred_p, pred_l = (xy[0, n_period - 1] - obj[:2]) * 1e3, (xy[0, -1] - obj[:2]) * 1e3
        key = (tuple(np.round(np.concatenate([q, m, obj]), 12)), int(k), tuple(dm))
        cache = station_cache if station_cache is not None else {}
        if (key, period) not in cache or (key, lookahead) not in cache:
            for d, xy_d in _station_path(scenario, start, target, BRAKE_CONFIGS[k],
                                         sorted({period, lookahead})).items():
                cache[(key, d)] = xy_d
        true_p = (cache[(key, period)] - obj[:2]) * 1e3
        true_l = (cache[(key, lookahead)] - obj[:2]) * 1e3
        out.append({"config": int(k), "dmotor": [float(v) for v in dm],
                    "station_period_dxy_mm": true_p.tolist(),
                    "rollout_period_dxy_mm": pred_p.tolist(),
                    "period_error_mm": float(np.linalg.norm(pred_p - true_p)),
                    "station_lookahead_dxy_mm": true_l.tolist(),
                    "rollout_lookahead_dxy_mm": pred_l.tolist(),
                    "lookahead_error_mm": float(np.linalg.norm(pred_l - true_l))})
    return out


def _station_path(scenario, start, motor, brakes, times):
    """The station's object (x, y) at each of `times` (s) under held commands from `start`."""
    sim, st = held_station(scenario, start, motor, brakes, 0.0)
    port = st.GetOutputPort("sim.object_pose")
    out = {}
    for t in times:
        sim.advance_to(t)
        out[t] = np.array(port.Eval(sim.station_context()))[:2]
    return out


def _wedged_case(scenario):
    s = copy.deepcopy(scenario)
    s.servo.current_limit = WEDGED["current_limit"]
    return s, mid_task_state(s, xy=WEDGED["xy"], squeeze=WEDGED["squeeze"])


def _fidelity_summary(cases, prefix=""):
    per = [f["period_error_mm"] for c in cases if not c["wedged"] for f in c["actions"]]
    look = [f["lookahead_error_mm"] for c in cases if not c["wedged"] for f in c["actions"]]
    wedged = [f for c in cases if c["wedged"] for f in c["actions"]]
    out = {f"{prefix}fidelity_period_mm_median": float(np.median(per)),
           f"{prefix}fidelity_period_mm_max": float(np.max(per)),
           f"{prefix}fidelity_lookahead_mm_median": float(np.median(look)),
           f"{prefix}fidelity_lookahead_mm_max": float(np.max(look))}
    if wedged:
        w = wedged[0]
        out[f"{prefix}wedged_station_period_mm"] = float(np.linalg.norm(w["station_period_dxy_mm"]))
        out[f"{prefix}wedged_rollout_period_mm"] = float(np.linalg.norm(w["rollout_period_dxy_mm"]))
        out[f"{prefix}wedged_period_error_mm"] = w["period_error_mm"]
        out[f"{prefix}wedged_lookahead_error_mm"] = w["lookahead_error_mm"]
    return out


def _design_info(scenario, engine) -> dict:
    c = scenario.controller
    return {"lookahead_s": c.horizon * c.horizon_step, "horizon": c.horizon,
            "horizon_step_s": c.horizon_step, "rollout_time_step_s": c.rollout_time_step,
            "rollout_time_step_beyond_period_s": c.rollout_time_step_beyond_period,
            "plant_steps_per_rollout": engine.plant_steps_per_rollout(c.horizon),
            "rollout_object_base": c.rollout_object_base,
            "rollout_contact_approximation": c.rollout_contact_approximation,
            "rollout_contact_approximation_beyond_period":
                c.rollout_contact_approximation_beyond_period,
            "rollout_processes": engine.processes, "workers": engine.workers,
            "rollouts_in_controller_process": engine.local,
            "helper_allocator": engine.allocator,
            "selection": c.selection,
            "rollouts_per_decision": MPPIParams.from_scenario(scenario).rollouts_per_decision}


class _Timer:
    """One design's controller and a context per start state, for interleaved decisions."""

    def __init__(self, scenario, starts, **engine_options):
        self.scenario = scenario
        self.engine = RolloutEngine(scenario, **engine_options)
        self.ctrl = HybridMPPIController(scenario, rollouts=self.engine, skip_approach=True)
        self.contexts = []
        for q, m, obj in starts:
            ctx = self.ctrl.CreateDefaultContext()
            self.ctrl.GetInputPort("joint_position_measured").FixValue(ctx, q)
            self.ctrl.GetInputPort("motor_position_measured").FixValue(ctx, m)
            self.ctrl.GetInputPort("object_pose_estimated").FixValue(ctx, obj)
            self.contexts.append(ctx)
        self.ms = []

    def decide(self, i: int, record: bool = True) -> float:
        ctx = self.contexts[i]
        t0 = time.perf_counter()
        self.ctrl._update(ctx, ctx.get_mutable_state())  # one decision (the periodic update)
        ms = (time.perf_counter() - t0) * 1e3
        if record:
            self.ms.append(ms)
        return ms


def bench_mppi(scenario, repeats: int = 5, start_xs=START_XS, fidelity: bool = True,
               extra: dict | None = None, echo=print) -> dict:
    """Times hybrid-MPPI decisions of the scenario's design ("new") and of today's design
    (`baseline_scenario`), interleaved decision by decision: `repeats` rounds over the
    mid-task start grasps at x in `start_xs` (each design's controller keeps its warm start per
    start, as in a trial), after one untimed warm-up decision each. `extra` maps names to
    further scenarios timed in the same rounds (variants to compare); with more than one rollout
    process the scenario's design is also timed with the previous split of its rollouts
    (`PREVIOUS_SPLIT`: part 0 in this process beside one helper asked for glibc's malloc, which
    it inherits mimalloc instead when this process runs with it, as under `drake-hand`; the JSON
    records `helper_allocator`). Fidelity: rollout vs
    station object displacement for `FIDELITY_ACTIONS` from each start (period 0.2 s and the
    design's lookahead) and for the wedged case (`WEDGED`, reported apart). Returns the dict
    written as JSON; timings are wall clock on a possibly shared machine, so the ratio
    `speedup_vs_baseline` is the figure to compare, with the load average beside it."""
    load_before = os.getloadavg()
    starts = [mid_task_state(scenario, xy=(x, scenario.object.initial_xy[1])) for x in start_xs]
    designs = {"new": scenario, "baseline": baseline_scenario(scenario)}
    designs.update(extra or {})
    options = {name: {} for name in designs}
    if scenario.controller.rollout_processes > 1:
        # The same design with the previous split: part 0 in this process beside one helper
        # (glibc's malloc unless this process has mimalloc; the rollouts are the same, only the
        # time differs).
        designs[PREVIOUS_SPLIT] = scenario
        options[PREVIOUS_SPLIT] = {"local": True, "allocator": "system"}
    timers = {name: _Timer(s, starts, **options[name]) for name, s in designs.items()}
    for t in timers.values():
        t.decide(0, record=False)  # helper processes start, caches fill
    probes, steal_before = [], cpu_steal_jiffies()
    for r in range(repeats):
        for i in range(len(starts)):
            probes.append(speed_probe_ms())  # the machine's speed at this round
            for name in (list(timers) if r % 2 == 0 else list(timers)[::-1]):
                timers[name].decide(i)
    load_after, steal_after = os.getloadavg(), cpu_steal_jiffies()
    res = {}
    new, base = timers["new"], timers["baseline"]
    res["decision_ms_median"] = float(np.median(new.ms))
    res["decision_ms_p95"] = float(np.percentile(new.ms, 95))
    res.update({k: v for k, v in _design_info(scenario, new.engine).items()})
    res["baseline_decision_ms_median"] = float(np.median(base.ms))
    res["baseline_decision_ms_p95"] = float(np.percentile(base.ms, 95))
    res["speedup_vs_baseline"] = res["baseline_decision_ms_median"] / res["decision_ms_median"]
    res["decision_ratio_per_round_median"] = float(np.median(np.asarray(new.ms)
                                                             / np.asarray(base.ms)))
    res["baseline"] = _design_info(designs["baseline"], base.engine)
    res["samples"] = scenario.controller.samples
    res["decisions_timed"] = len(new.ms)
    res["decision_ms_all"] = new.ms
    res["baseline_decision_ms_all"] = base.ms
    res.update(_machine_speed(probes, new.ms, steal_before, steal_after))
    for name, t in timers.items():
        if name not in ("new", "baseline"):
            res.setdefault("variants", {})[name] = {
                **_design_info(t.scenario, t.engine),
                "decision_ms_median": float(np.median(t.ms)),
                "decision_ms_p95": float(np.percentile(t.ms, 95)),
                "ratio_to_new": float(np.median(t.ms) / np.median(new.ms)),
                "ratio_to_new_per_round_median": float(np.median(np.asarray(t.ms)
                                                                 / np.asarray(new.ms)))}
    for t in timers.values():
        t.engine.close()
    echo(f"decisions: new {res['decision_ms_median']:.0f} ms median, "
         f"{res['decision_ms_p95']:.0f} p95 ({res['lookahead_s']:.1f} s lookahead); baseline "
         f"{res['baseline_decision_ms_median']:.0f} ms ({res['baseline']['lookahead_s']:.1f} s): "
         f"speedup {res['speedup_vs_baseline']:.2f}x; load {load_before[0]:.2f}")
    echo(f"machine speed: {res['slowed_rounds']} of {len(probes)} rounds slowed (speed probe "
         f"above {SLOW_PROBE_RATIO}x its fastest {res['speed_probe_ms_min']:.1f} ms, at most "
         f"{max(probes) / res['speed_probe_ms_min']:.1f}x); steal "
         f"{100 * (res['cpu_steal_fraction'] or 0):.1f} % of CPU time")
    if fidelity:
        cache_nominal, cache_wedged = {}, {}
        wedged_sc, wedged_start = _wedged_case(scenario)
        for prefix, s in (("", scenario), ("baseline_", designs["baseline"])):
            engine = RolloutEngine(s, processes=1)
            cases = [{"start_x_mm": x * 1e3, "wedged": False, "start": _start_json(st),
                      "actions": rollout_fidelity(s, engine, st, FIDELITY_ACTIONS, cache_nominal)}
                     for x, st in zip(start_xs, starts)]
            ws = copy.deepcopy(s)
            ws.servo.current_limit = WEDGED["current_limit"]
            wengine = RolloutEngine(ws, processes=1)
            cases.append({"wedged": True, "start": _start_json(wedged_start),
                          "current_limit": WEDGED["current_limit"],
                          "actions": rollout_fidelity(ws, wengine, wedged_start,
                                                      [WEDGED["action"]], cache_wedged)})
            res.update(_fidelity_summary(cases, prefix))
            res[f"{prefix}fidelity_cases"] = cases
        echo(f"fidelity (rollout vs station object displacement): new median "
             f"{res['fidelity_period_mm_median']:.2f} mm per 0.2 s (max "
             f"{res['fidelity_period_mm_max']:.2f}), {res['fidelity_lookahead_mm_median']:.2f} "
             f"mm over the lookahead (max {res['fidelity_lookahead_mm_max']:.2f}); baseline "
             f"{res['baseline_fidelity_period_mm_median']:.2f} / "
             f"{res['baseline_fidelity_lookahead_mm_median']:.2f} mm; wedged: station "
             f"{res['wedged_station_period_mm']:.2f} mm, rollout "
             f"{res['wedged_rollout_period_mm']:.2f} mm (baseline "
             f"{res['baseline_wedged_rollout_period_mm']:.2f} mm) per 0.2 s")
    res["targets"] = {"decision_ms_median": 200.0, "decision_ms_p95": 250.0, "lookahead_s": 1.0,
                      "fidelity_period_mm_median": 1.5, "fidelity_lookahead_mm_median": 2.0}
    res["load_average"] = {"before": list(load_before), "after_timing": list(load_after),
                           "end": list(os.getloadavg())}
    res["environment"] = {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OMP_WAIT_POLICY")}
    res["machine"] = machine_info()
    return res


def _machine_speed(probes, decision_ms, steal_before, steal_after) -> dict:
    """How fast the machine ran at each round (`speed_probe_ms`, one before each start's
    decisions), the rounds it ran slowed (probe above SLOW_PROBE_RATIO x the run's fastest),
    the new design's decisions in the other rounds (reported beside the figures over all of
    them, never instead), and the hypervisor's steal share of the CPU time over the timing."""
    probes = np.asarray(probes, dtype=float)
    ms = np.asarray(decision_ms, dtype=float)
    usual = probes <= SLOW_PROBE_RATIO * probes.min()
    steal = None
    if steal_before and steal_after and steal_after[1] > steal_before[1]:
        steal = (steal_after[0] - steal_before[0]) / (steal_after[1] - steal_before[1])
    return {"speed_probe_ms_all": probes.tolist(), "speed_probe_ms_min": float(probes.min()),
            "slowed_rounds": int((~usual).sum()),
            "decision_ms_median_usual_speed": float(np.median(ms[usual])),
            "decision_ms_p95_usual_speed": float(np.percentile(ms[usual], 95)),
            "cpu_steal_fraction": steal}


def _start_json(start) -> dict:
    q, m, obj = start
    return {"q": np.asarray(q).tolist(), "motors": np.asarray(m).tolist(),
            "object": np.asarray(obj).tolist()}
