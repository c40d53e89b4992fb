"""Trial metrics as in the paper's Table I, computed from recorded time series.

- average pose error: mean planar distance (mm) between the estimate and ground truth over the
  manipulation (from first contact to the end of the trial); undefined in fiducial mode;
- success: the *horizontal* distance (along the hand's x axis, the horizontal of the paper's
  figures) between the ground-truth object and the goal falls below `success_distance` (1 mm)
  within `timeout_after_contact` (60 s) after first contact. The paper's successful trials
  still end 7-8 mm from the goal in the plane, which is why the test is on x alone
  (`TaskConfig.success_axis: xy` makes it planar);
- final goal distance: planar distance (mm) from the ground-truth object to the goal at the end;
- execution time: from first contact to success (or to the end of a failed trial).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np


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

    def append(self, t, true_xy, est_xy, est_std, phase, config=-1, decision_ms=0.0):
        self.t.append(float(t))
        self.true_xy.append([float(v) for v in true_xy])
        self.est_xy.append([float(v) for v in est_xy])
        self.est_std.append([float(v) for v in est_std])
        self.phase.append(int(phase))
        self.config.append(int(config) if phase else -1)
        self.decision_ms.append(float(decision_ms) if phase else 0.0)

    def arrays(self):
        return (np.asarray(self.t), np.asarray(self.true_xy).reshape(-1, 2),
                np.asarray(self.est_xy).reshape(-1, 2))


def goal_errors(true_xy, goal_xy, axis: str = "x"):
    """(success-test distance, planar distance) in m from the object to the goal."""
    d = np.asarray(true_xy) - np.asarray(goal_xy)
    planar = np.linalg.norm(d, axis=-1)
    return (np.abs(d[..., 0]) if axis == "x" else planar), planar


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
    return {
        "success": success_time is not None,
        "avg_pose_error_mm": avg_err,
        "final_goal_distance_mm": float(planar * 1e3),
        "final_horizontal_error_mm": float(horiz * 1e3),
        "execution_time_s": (float(end - first_contact_time)
                             if first_contact_time is not None else None),
        "first_contact_time_s": first_contact_time,
    }
