"""Where the proximity filter's pose error comes from, read off recorded trials' series (0.1 s
samples of the true and estimated object position after first contact):

1. the error while the object is still (planar speed below 2 mm/s) against while it moves
   (above 5 mm/s);
2. the error while still by the number of beams that end on the object at the estimate;
3. the estimate's x error against the object's x velocity (a lag shows as an error opposite
   to the velocity that grows with it; "delay" = -mean error / mean velocity);
4. where the series has the measured joints: the error while the object is still, with the
   hand still and with it moving (a finger joint faster than HAND_MOVING), and the estimate's
   drift in those samples (how fast its error grows);
5. in the realistic world, the signed error while still, against the fields drawn for the
   trial (Spearman): a sensing bias shows as a shift with the cone or the object's scale.

Each is computed on the evaluation seeds and on tuning seeds separately: a finding that is
real shows in both.

    python docs/analysis/pose_error_anatomy.py [DIR ...]

With directories (experiment outputs), those runs' proximity trials instead of the four sets.
"""

import glob
import json
import sys

import numpy as np
from scipy.stats import spearmanr

SETS = {
    "nominal, evaluation 10000-10029":
        "docs/results/step_success/three_modes_nominal/trials/proximity_*.json",
    "realistic, evaluation 10000-10029":
        "docs/results/step_success/three_modes_realistic/trials/proximity_*.json",
    "realistic, tuning 0-14":
        "docs/results/motion_noise/real_tune_base/trials/proximity_*.json",
    "realistic without the range offsets, tuning 0-14":
        "docs/results/realistic_ablation/no_offset/trials/proximity_*.json",
    # Tuning seeds 0-9 again with the measured joints in the series (the same series to the
    # last digit as docs/results/motion_finger_gains/{nom,real}_base).
    "nominal with joints, tuning 0-9":
        "docs/results/pose_error_anatomy/nom_tune_joints/trials/proximity_*.json",
    "realistic with joints, tuning 0-9":
        "docs/results/pose_error_anatomy/real_tune_joints/trials/proximity_*.json",
}
STILL, MOVING = 0.002, 0.005  # m/s, planar speed of the true object
HAND_MOVING = 0.02  # rad/s, the fastest finger joint's speed
SPEED_BINS = ((-np.inf, -2), (-2, 2), (2, 5), (5, 10), (10, 20), (20, 40), (40, np.inf))  # mm/s
FIELDS = ("tof_cone_half_angle_deg", "object_scale", "tof_noise_std_mm", "tof_glitch_probability",
          "table_friction", "pad_friction", "object_mass", "servo_current_limit")


def samples(trial):
    """(err (n, 2) mm, speed (n,) m/s, vx (n,) m/s, beams on the object (n,), fastest joint
    (n,) rad/s or NaN, error growth (n,) mm/s) at the samples after first contact that have
    an estimate and a central-difference velocity."""
    s = trial["series"]
    t, true, est = np.array(s["t"]), np.array(s["true_xy"]), np.array(s["est_xy"])
    v = np.full(true.shape, np.nan)
    v[1:-1] = (true[2:] - true[:-2]) / (t[2:] - t[:-2])[:, None]
    ok = (np.all(np.isfinite(est), axis=1) & np.all(np.isfinite(v), axis=1)
          & (t >= (trial["first_contact_time_s"] or 0.0)))
    beams = np.array(s["beams_on_object"], float)
    joint_speed = np.full(len(t), np.nan)
    if s.get("joint_position"):
        q = np.array(s["joint_position"])
        joint_speed[1:-1] = np.abs((q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]).max(axis=1)
    e = np.linalg.norm(est - true, axis=1) * 1e3
    growth = np.full(len(t), np.nan)
    growth[1:-1] = (e[2:] - e[:-2]) / (t[2:] - t[:-2])
    return ((est[ok] - true[ok]) * 1e3, np.linalg.norm(v[ok], axis=1), v[ok, 0], beams[ok],
            joint_speed[ok], growth[ok])


def main() -> None:
    sets = ({d: f"{d.rstrip('/')}/trials/proximity_*.json" for d in sys.argv[1:]}
            if len(sys.argv) > 1 else SETS)
    for name, pattern in sets.items():
        trials = [json.load(open(f)) for f in sorted(glob.glob(pattern))]
        if not trials:
            print(f"{name}: no trials at {pattern}")
            continue
        per = [samples(t) for t in trials]
        err = np.concatenate([p[0] for p in per])
        speed = np.concatenate([p[1] for p in per])
        vx = np.concatenate([p[2] for p in per]) * 1e3
        beams = np.concatenate([p[3] for p in per])
        joint_speed = np.concatenate([p[4] for p in per])
        growth = np.concatenate([p[5] for p in per])
        still, moving = speed < STILL, speed > MOVING
        e = np.linalg.norm(err, axis=1)
        print(f"{name}: {len(trials)} trials, {len(e)} samples")
        print(f"  error: all {e.mean():.2f} mm; still {e[still].mean():.2f} mm "
              f"({still.mean():.0%} of samples); moving {e[moving].mean():.2f} mm "
              f"({moving.mean():.0%}); mean signed (x, y) {err[:, 0].mean():+.2f}, "
              f"{err[:, 1].mean():+.2f} mm")
        split = [f"{int(k)}: {e[still & (beams == k)].mean():.2f} mm ({np.sum(still & (beams == k))})"
                 for k in np.unique(beams[still]) if np.sum(still & (beams == k)) > 20]
        print(f"  error while still by beams on the object: {', '.join(split)}")
        if np.isfinite(joint_speed).any():
            for label, hand in (("still", joint_speed <= HAND_MOVING),
                                ("moving", joint_speed > HAND_MOVING)):
                sel = still & hand
                print(f"  object still, hand {label}: {sel.mean():.0%} of samples, error "
                      f"{e[sel].mean():.2f} mm, error growth {np.nanmean(growth[sel]):+.2f} mm/s")
        print("  x error by x velocity (mm/s): n, mean x error (mm), delay (ms)")
        for lo, hi in SPEED_BINS:
            sel = (vx >= lo) & (vx < hi)
            if sel.sum() < 5:
                continue
            delay = (-err[sel, 0].mean() / vx[sel].mean() * 1e3 if abs(vx[sel].mean()) > 2
                     else np.nan)
            print(f"    [{lo:>5}, {hi:>5}): {sel.sum():5d}  {err[sel, 0].mean():+.2f}  "
                  f"{delay:5.0f}")
        share = (e[speed > 0.02].sum() / e.sum())
        print(f"  samples faster than 20 mm/s: {np.mean(speed > 0.02):.1%} of samples, "
              f"{share:.0%} of the summed error")
        if "world" in trials[0] and trials[0]["world"]:
            ex = np.array([p[0][p[1] < STILL, 0].mean() for p in per])
            ey = np.array([p[0][p[1] < STILL, 1].mean() for p in per])
            print(f"  signed error while still, per trial: x {ex.mean():+.2f} +- {ex.std(ddof=1):.2f}"
                  f", y {ey.mean():+.2f} +- {ey.std(ddof=1):.2f} mm; Spearman against the draws:")
            for field in FIELDS:
                x = np.array([t["world"][field] for t in trials])
                (rx, px), (ry, py) = spearmanr(x, ex), spearmanr(x, ey)
                print(f"    {field:26s} x: rho {rx:+.2f} p {px:.3f}   y: rho {ry:+.2f} p {py:.3f}")


if __name__ == "__main__":
    main()
