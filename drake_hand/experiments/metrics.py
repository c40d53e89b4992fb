"""Trial metrics as in the paper's Table I, computed from recorded time series.

- average pose error: mean planar distance (mm) between the estimate and ground truth over the
  manipulation (from first contact to the end of the trial); undefined in fiducial mode;
- success: the *horizontal* distance (along the hand's x axis, the horizontal of the paper's
  figures) between the ground-truth object and the goal falls below `success_distance` (1 mm)
  within `timeout_after_contact` (60 s) after first contact. The paper's successful trials
  still end 7-8 mm from the goal in the plane, which is why the test is on x alone
  (`TaskConfig.success_axis: xy` makes it planar);
- final goal distance: planar distance (mm) from the ground-truth object to the goal at the end;
- execution time: from first contact to success (or to the end of a failed trial);
- estimate lost: the estimate's planar error stays above 10 mm for more than 2 s after first
  contact (`lost_episodes`); the summary gives the first such episode's start and the time
  spent lost in all of them;
- estimate consistency (`estimate_consistency`): whether the filter's spread covers its error,
  the normalized estimation error squared of each sample, NEES = (e_x / s_x)^2 + (e_y / s_y)^2
  (e the estimate's error, s its reported standard deviation per axis), over the manipulation:
  its median as an error-to-spread ratio sqrt(NEES / 2) (0.83 for a consistent Gaussian
  estimate) and the share of samples outside the estimate's 99 % ellipse (NEES above the
  chi-square 99 % point with 2 degrees of freedom: 1 % when consistent), and the ratio at first
  contact, where the controller's close phase acts on the estimate.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from scipy import stats


@dc.dataclass
class TrialSeries:
    """Samples (s, m) recorded during a trial."""

    t: list = dc.field(default_factory=list)
    true_xy: list = dc.field(default_factory=list)
    est_xy: list = dc.field(default_factory=list)
    est_std: list = dc.field(default_factory=list)  # sqrt of the covariance diagonal (x, y)
    phase: list = dc.field(default_factory=list)  # 0 approach, 1 manipulation
    config: list = dc.field(default_factory=list)  # MPPI's brake configuration (0..8), -1 before
    decision_ms: list = dc.field(default_factory=list)  # wall time of MPPI's latest decision
    # The estimator's diagnostics (append_estimator): effective sample size at its last update,
    # beams whose expected reading at the estimate ends on the object (-1: not known).
    ess: list = dc.field(default_factory=list)
    beams_on_object: list = dc.field(default_factory=list)
    # The measured finger joints (6, rad, JOINT_NAMES order: the estimator's and the motion
    # model's input), to tell a stalled object from a still hand (append_joints).
    joint_position: list = dc.field(default_factory=list)

    def append(self, t, true_xy, est_xy, est_std, phase, config=-1, decision_ms=0.0):
        self.t.append(float(t))
        self.true_xy.append([float(v) for v in true_xy])
        self.est_xy.append([float(v) for v in est_xy])
        self.est_std.append([float(v) for v in est_std])
        self.phase.append(int(phase))
        self.config.append(int(config) if phase else -1)
        self.decision_ms.append(float(decision_ms) if phase else 0.0)

    def append_estimator(self, ess, beams_on_object):
        self.ess.append(float(ess))
        self.beams_on_object.append(int(beams_on_object))

    def append_joints(self, q6):
        self.joint_position.append([float(v) for v in q6])

    def arrays(self):
        return (np.asarray(self.t), np.asarray(self.true_xy).reshape(-1, 2),
                np.asarray(self.est_xy).reshape(-1, 2))


def goal_errors(true_xy, goal_xy, axis: str = "x"):
    """(success-test distance, planar distance) in m from the object to the goal."""
    d = np.asarray(true_xy) - np.asarray(goal_xy)
    planar = np.linalg.norm(d, axis=-1)
    return (np.abs(d[..., 0]) if axis == "x" else planar), planar


# The estimate is "lost" while its planar error exceeds LOST_ERROR for longer than LOST_AFTER.
LOST_ERROR = 0.010  # m
LOST_AFTER = 2.0  # s


def lost_episodes(t, err, threshold: float = LOST_ERROR, min_duration: float = LOST_AFTER):
    """[(start, duration)] (s) of the runs of samples with err > threshold (m) that last longer
    than min_duration; a run still open at the last sample ends there."""
    t = np.asarray(t, float)
    over = np.asarray(err, float) > threshold
    out = []
    k = 0
    while k < len(t):
        if not over[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(t) and over[j + 1]:
            j += 1
        end = t[j + 1] if j + 1 < len(t) else t[j]
        if end - t[k] > min_duration:
            out.append((float(t[k]), float(end - t[k])))
        k = j + 1
    return out


# NEES above this: the error outside the estimate's 99 % ellipse (chi-square, 2 dof)
NEES_99 = float(stats.chi2.ppf(0.99, df=2))


def nees(true_xy, est_xy, est_std) -> np.ndarray:
    """Normalized estimation error squared per sample (est_std (n, 2), m; a zero spread gives
    inf for any error)."""
    e = np.asarray(est_xy, float) - np.asarray(true_xy, float)
    s = np.asarray(est_std, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(s > 0, e / s, np.where(e == 0, 0.0, np.inf))
    return np.sum(z * z, axis=-1)


def estimate_consistency(t, true_xy, est_xy, est_std, first_contact_time) -> dict:
    """The consistency metrics of the module docstring (None without a spread or a contact)."""
    t = np.asarray(t, float)
    none = {"error_to_spread_median": None, "error_outside_99_fraction": None,
            "error_to_spread_at_contact": None}
    if first_contact_time is None or not len(est_std) or len(est_std) != len(t):
        return none
    n = nees(true_xy, est_xy, est_std)
    after = t >= first_contact_time
    if not after.any():
        return none
    at_contact = int(np.argmax(after))
    return {"error_to_spread_median": float(np.median(np.sqrt(n[after] / 2))),
            "error_outside_99_fraction": float(np.mean(n[after] > NEES_99)),
            "error_to_spread_at_contact": float(np.sqrt(n[at_contact] / 2))}


def summarize(series: TrialSeries, goal_xy, first_contact_time: float | None,
              success_time: float | None, sensing: str, success_axis: str = "x") -> dict:
    """The metrics of one trial (mm, s), as in the paper's table."""
    t, true_xy, est_xy = series.arrays()
    after = t >= (first_contact_time if first_contact_time is not None else np.inf)
    err = np.linalg.norm(est_xy - true_xy, axis=1) * 1e3
    avg_err = float(np.mean(err[after])) if sensing != "fiducial" and after.any() else None
    horiz, planar = (goal_errors(true_xy[-1], goal_xy, success_axis) if len(t)
                     else (np.nan, np.nan))
    end = success_time if success_time is not None else (t[-1] if len(t) else np.nan)
    lost = (lost_episodes(t[after], err[after] * 1e-3)
            if sensing != "fiducial" and after.any() else [])
    consistency = estimate_consistency(t, true_xy, est_xy, series.est_std,
                                       first_contact_time if sensing != "fiducial" else None)
    return {
        **consistency,
        "estimate_lost": bool(lost),
        "estimate_lost_at_s": lost[0][0] if lost else None,
        "estimate_lost_duration_s": float(sum(d for _, d in lost)),
        "success": success_time is not None,
        "avg_pose_error_mm": avg_err,
        "final_goal_distance_mm": float(planar * 1e3),
        "final_horizontal_error_mm": float(horiz * 1e3),
        "execution_time_s": (float(end - first_contact_time)
                             if first_contact_time is not None else None),
        "first_contact_time_s": first_contact_time,
    }
