"""The particle filter's error at the grasps a trial holds still, with the trial's own realistic
sensing and with each sensing mismatch taken away (docs/realistic_world.md, "At the task's
grasps").

`still_grasp_floor.py` holds the preset grasp. This script takes the grasps that recorded
realistic trials actually held: samples after first contact where the object moved slower
than 2 mm/s and no finger joint faster than 0.02 rad/s (the split of `pose_error_anatomy.py`),
at most `PER_TRIAL` per trial, at least 1 s apart. At each, the measured joints are held and the
object stays at its true position; readings come from the station's ray caster with that
trial's drawn sensing (noise, glitch rate, cone, per-sensor offsets, object scale), and the
filter (the nominal model, as in the trial) runs `STEPS` updates (3 s) from particles drawn
about the true pose. The error is the mean over updates 30-90. The same grasps are then run with
one mismatch at its nominal value at a time ("without ..."), with one mismatch alone ("only
..."), without both the cone and the offsets, with the nominal sensing, with cone-aware filters
(at the realistic range's middle, and at the trial's own cone as after a calibration), and,
with the full realistic sensing, from the trial's recorded estimate instead of the truth (does
the filter pull a wrong estimate back at that grasp, or keep it?).

    python docs/analysis/task_grasp_floor.py [TRIAL_DIR ...]

(default: the realistic tuning run with the joints, seeds 0-9). Output:
docs/results/pose_error_anatomy/task_grasp_floor.txt.
"""

import copy
import glob
import json
import sys

import numpy as np
from scipy import stats

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.experiments.bench import GraspData
from drake_hand.scenario import Scenario, load_scenario
from drake_hand.sensing.encoders import joint_encoder_offsets
from drake_hand.station.world import station_scenario

DEFAULT_DIRS = ("docs/results/pose_error_anatomy/real_tune_joints",)
STILL = 0.002  # m/s, the object's planar speed
HAND_MOVING = 0.02  # rad/s, the fastest finger joint
PER_TRIAL = 6
MIN_GAP_S = 1.0
STEPS = 90
AVERAGE_FROM = 30
# The sensing fields of the world, each with its nominal value (the model's).
NOMINAL = {"tof_noise_std_mm": None, "tof_glitch_probability": None,
           "tof_cone_half_angle_deg": 0.0, "tof_offset_mm": None, "object_scale": 1.0}
# Filters other than the trial's, run under the trial's realistic sensing: estimator fields
# ("drawn": the trial's own cone, as a filter would have it after calibrating the sensor).
FILTERS = {"a cone-aware filter (6 degrees, 7 rays)": {"cone_half_angle_deg": 6.0,
                                                       "cone_rays": 7},
           "a cone-aware filter at the drawn cone (7 rays)": {"cone_half_angle_deg": "drawn",
                                                             "cone_rays": 7}}


def still_grasps(trial) -> list:
    """[(t, q6, true xy, recorded estimate xy)] at the trial's still samples (see above)."""
    s = trial["series"]
    t = np.array(s["t"])
    true, est = np.array(s["true_xy"]), np.array(s["est_xy"])
    q = np.array(s["joint_position"])
    v = np.full(len(t), np.nan)
    w = np.full(len(t), np.nan)
    v[1:-1] = np.linalg.norm((true[2:] - true[:-2]) / (t[2:] - t[:-2])[:, None], axis=1)
    w[1:-1] = np.abs((q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]).max(axis=1)
    ok = ((t >= (trial["first_contact_time_s"] or 0.0)) & (v < STILL) & (w <= HAND_MOVING)
          & np.all(np.isfinite(est), axis=1))
    picked, last = [], -np.inf
    for k in np.flatnonzero(ok):
        if t[k] - last >= MIN_GAP_S:
            picked.append((t[k], q[k], true[k], est[k]))
            last = t[k]
    if len(picked) > PER_TRIAL:  # spread over the trial
        picked = [picked[i] for i in np.linspace(0, len(picked) - 1, PER_TRIAL).astype(int)]
    return picked


def world_sensing(nominal: Scenario, world: dict, drop: tuple = (), only: str | None = None,
                  only_nominal: bool = False) -> Scenario:
    """The station's scenario for the trial's drawn sensing (dynamics fields left out: the
    object does not move here); `drop` names the sensing fields kept at their nominal values,
    `only` the one field drawn (the others nominal)."""
    values = {} if only_nominal else {k: v for k, v in world.items() if k in NOMINAL}
    for field in drop:
        values.pop(field, None)
    if only is not None:
        values = {only: values[only]}
    return station_scenario(nominal, values)


def filter_error_mm(model: Scenario, sensing: Scenario, q6, xy, start_xy, seed: int) -> float:
    """The mean planar error (mm) of updates AVERAGE_FROM..STEPS at the held grasp q6: the
    sensors read at q6, the filter gets q6 as `sensing`'s encoders read it (its
    `encoders.offset_deg`)."""
    est = ParticleFilterEstimator(model)
    data = GraspData(sensing)
    pose = np.array([xy[0], xy[1], 0.0])
    rng = np.random.default_rng(seed)
    measured = np.asarray(q6, float) + joint_encoder_offsets(sensing.encoders)
    s = est.initial_state(around=np.array([start_xy[0], start_xy[1], 0.0]))
    errors = []
    for _ in range(STEPS + 1):
        s = est.step(s, measured, data.readings(q6, pose, rng))
        errors.append(np.linalg.norm(s.mean[:2] - pose[:2]) * 1e3)
    return float(np.mean(errors[AVERAGE_FROM:]))


def main(dirs) -> None:
    nominal = load_scenario()  # the realistic scenario's task and models are the default's
    nominal.world = type(nominal.world)()
    rows = []
    for d in dirs:
        for path in sorted(glob.glob(f"{d}/trials/proximity_*.json")):
            trial = json.load(open(path))
            model = copy.deepcopy(nominal)
            model.object.initial_xy = list(trial["series"]["true_xy"][0])
            world = trial["world"]
            for k, (t, q6, xy, est_xy) in enumerate(still_grasps(trial)):
                seed = trial["seed"] * 100 + k
                row = {"seed": trial["seed"], "t": t, "recorded": 1e3 * float(
                    np.linalg.norm(est_xy - xy))}
                row["realistic"] = filter_error_mm(model, world_sensing(nominal, world),
                                                   q6, xy, xy, seed)
                row["nominal"] = filter_error_mm(model, world_sensing(nominal, world,
                                                                      only_nominal=True),
                                                 q6, xy, xy, seed)
                for field in NOMINAL:
                    row[f"without {field}"] = filter_error_mm(
                        model, world_sensing(nominal, world, drop=(field,)), q6, xy, xy, seed)
                for field in NOMINAL:
                    row[f"only {field}"] = filter_error_mm(
                        model, world_sensing(nominal, world, only=field), q6, xy, xy, seed)
                row["realistic, from the recorded estimate"] = filter_error_mm(
                    model, world_sensing(nominal, world), q6, xy, est_xy, seed)
                row["without the cone and the offsets"] = filter_error_mm(
                    model, world_sensing(nominal, world, drop=("tof_cone_half_angle_deg",
                                                               "tof_offset_mm")),
                    q6, xy, xy, seed)
                for name, fields in FILTERS.items():
                    other = copy.deepcopy(model)
                    for field, value in fields.items():
                        if value == "drawn":
                            value = world["tof_cone_half_angle_deg"]
                        setattr(other.estimator, field, value)
                    row[f"realistic, {name}"] = filter_error_mm(
                        other, world_sensing(nominal, world), q6, xy, xy, seed)
                    if "drawn" in fields.values():
                        row[f"only the cone, {name}"] = filter_error_mm(
                            other, world_sensing(nominal, world, only="tof_cone_half_angle_deg"),
                            q6, xy, xy, seed)
                rows.append(row)
                print(f"seed {row['seed']} t={t:5.1f} s: " + ", ".join(
                    f"{name} {v:.2f}" for name, v in row.items() if name not in ("seed", "t")),
                    flush=True)
    names = [n for n in rows[0] if n not in ("seed", "t")]
    print(f"\n{len(rows)} still grasps of {len({r['seed'] for r in rows})} trials "
          f"({', '.join(dirs)}); mean error over updates {AVERAGE_FROM}-{STEPS} (mm):")
    base = np.array([r["realistic"] for r in rows])
    floor = np.array([r["nominal"] for r in rows])
    cone = np.array([r["only tof_cone_half_angle_deg"] for r in rows])
    for name in names:
        v = np.array([r[name] for r in rows])
        line = f"  {name}: {v.mean():.2f} (median {np.median(v):.2f})"
        if name.startswith("only the cone,"):
            p = stats.wilcoxon(v, cone).pvalue
            line += (f"; paired against the thin-beam filter under the cone alone "
                     f"{np.mean(v - cone):+.2f}, Wilcoxon p = {p:.2g}")
        elif name.startswith("only"):
            p = stats.wilcoxon(v, floor).pvalue
            line += f"; paired against nominal {np.mean(v - floor):+.2f}, Wilcoxon p = {p:.2g}"
        elif name not in ("realistic", "recorded"):
            p = stats.wilcoxon(v, base).pvalue
            line += f"; paired against realistic {np.mean(v - base):+.2f}, Wilcoxon p = {p:.2g}"
        print(line)


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT_DIRS)
