"""Results of many trials: the paper's table, Mann-Whitney U tests, and figures (matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import stats

MODES = ("fiducial", "proximity", "tactile")


def _values(results, sensing, key, successful_only=False):
    vals = [r[key] for r in results if r["sensing"] == sensing
            and r.get(key) is not None and (r["success"] or not successful_only)]
    return np.asarray(vals, dtype=float)


def _fmt(v):
    return "-" if len(v) == 0 else f"{np.mean(v):.1f} ± {np.std(v):.1f}"


def results_table(results) -> str:
    """The paper's Table I as Markdown (execution time over successful trials, as the paper)."""
    rows = ["| | Avg. pose err. (mm) | Success | Goal dist (mm) | Exec. time (s) | RTF |",
            "|---|---|---|---|---|---|"]
    for mode in MODES:
        rs = [r for r in results if r["sensing"] == mode]
        if not rs:
            continue
        n_ok = sum(r["success"] for r in rs)
        rows.append(
            f"| {mode} | {_fmt(_values(results, mode, 'avg_pose_error_mm'))} | {n_ok}/{len(rs)} "
            f"| {_fmt(_values(results, mode, 'final_goal_distance_mm'))} "
            f"| {_fmt(_values(results, mode, 'execution_time_s', successful_only=True))} "
            f"| {_fmt(_values(results, mode, 'real_time_factor'))} |")
    return "\n".join(rows)


def significance(results) -> dict:
    """Two-sided Mann-Whitney U tests, proximity vs tactile (the paper's comparisons)."""
    out = {}
    for key in ("avg_pose_error_mm", "final_goal_distance_mm", "execution_time_s"):
        successful = key == "execution_time_s"  # as in the table: successful trials only
        a = _values(results, "proximity", key, successful)
        b = _values(results, "tactile", key, successful)
        if len(a) >= 2 and len(b) >= 2:
            res = stats.mannwhitneyu(a, b, alternative="two-sided")
            out[key] = {"U": float(res.statistic), "p": float(res.pvalue),
                        "n_proximity": int(len(a)), "n_tactile": int(len(b))}
    return out


def plot_results(results, out_dir: Path) -> list[Path]:
    """Fig. 4 (bars with one-standard-deviation error bars) and Fig. 5 (error over time)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
    for ax, (key, label) in zip(axes, (("avg_pose_error_mm", "avg. pose error (mm)"),
                                       ("final_goal_distance_mm", "final goal distance (mm)"),
                                       ("execution_time_s", "execution time (s)"))):
        modes = [m for m in MODES if len(_values(results, m, key))]
        means = [np.mean(_values(results, m, key)) for m in modes]
        stds = [np.std(_values(results, m, key)) for m in modes]
        ax.bar(modes, means, yerr=stds, capsize=4, color=["#2a9d3f", "#d62828", "#777777"][:len(modes)])
        ax.set_title(label, fontsize=9)
    fig.tight_layout()
    p = out_dir / "results_bars.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)

    fig, ax = plt.subplots(figsize=(6, 3.2))
    for mode, color in (("proximity", "#d62828"), ("tactile", "#555555")):
        curves = []
        for r in results:
            if r["sensing"] != mode or r.get("first_contact_time_s") is None:
                continue
            s = r["series"]
            t = np.asarray(s["t"]) - r["first_contact_time_s"]
            e = np.linalg.norm(np.asarray(s["est_xy"]) - np.asarray(s["true_xy"]), axis=1) * 1e3
            keep = t >= 0
            curves.append((t[keep], e[keep]))
        if not curves:
            continue
        grid = np.arange(0, max(c[0][-1] for c in curves) + 1e-9, 0.5)
        vals = np.array([np.interp(grid, c[0], c[1], right=np.nan) for c in curves])
        m, sd = np.nanmean(vals, axis=0), np.nanstd(vals, axis=0)
        ax.plot(grid, m, color=color, label=mode)
        ax.fill_between(grid, m - sd, m + sd, color=color, alpha=0.2)
    ax.set_xlabel("time since first contact (s)")
    ax.set_ylabel("pose error (mm)")
    ax.legend()
    fig.tight_layout()
    p = out_dir / "pose_error_over_time.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    paths.append(p)
    return paths
