"""Results of many trials: the paper's Table I with a reviewer's statistics, the tests, figures.

Definitions (the paper's, Lancaster et al. 2022, Table I):
- average pose error: over all trials (each trial's mean error after first contact);
- goal distance and execution time: over the SUCCESSFUL trials; the goal distance over all
  trials is an extra column;
- spread: sample standard deviation (ddof = 1);
- 95 % intervals: bootstrap (BCa, 9999 resamples, fixed generator) for means, exact
  Clopper-Pearson binomial for success rates;
- tests, proximity vs tactile (and every other pair of modes): two-sided Mann-Whitney U on
  the metrics (as the paper), Fisher's exact test on the success counts.
"""

from __future__ import annotations

import csv
import dataclasses as dc
import html
import io
import itertools
import json
import warnings
from pathlib import Path

import numpy as np
from scipy import stats

MODES = ("fiducial", "proximity", "tactile")
BOOTSTRAP_RESAMPLES = 9999


@dc.dataclass(frozen=True)
class Metric:
    name: str  # column id in the summary and CSV
    key: str  # the trial result's key
    successful_only: bool
    label: str


METRICS = (
    Metric("avg_pose_error_mm", "avg_pose_error_mm", False, "Avg. pose err. (mm)"),
    Metric("goal_distance_mm", "final_goal_distance_mm", True, "Goal dist. (mm), successful"),
    Metric("goal_distance_all_mm", "final_goal_distance_mm", False, "Goal dist. (mm), all"),
    Metric("execution_time_s", "execution_time_s", True, "Exec. time (s), successful"),
    Metric("real_time_factor", "real_time_factor", False, "RTF"),
)
TESTED = ("avg_pose_error_mm", "goal_distance_mm", "goal_distance_all_mm", "execution_time_s")


def _values(results, sensing, key, successful_only=False):
    vals = [r[key] for r in results if r["sensing"] == sensing
            and r.get(key) is not None and (r["success"] or not successful_only)]
    return np.asarray(vals, dtype=float)


def metric_values(results, sensing: str, metric: Metric) -> np.ndarray:
    return _values(results, sensing, metric.key, metric.successful_only)


def describe(values) -> dict:
    """n, mean, sample sd (ddof = 1; None below 2 values) and the mean's 95 % bootstrap
    interval (BCa; None below 2 values; [mean, mean] when every value is the same)."""
    v = np.asarray(values, dtype=float)
    n = int(v.size)
    if n == 0:
        return {"n": 0, "mean": None, "sd": None, "ci95": None}
    mean = float(np.mean(v))
    if n < 2:
        return {"n": n, "mean": mean, "sd": None, "ci95": None}
    sd = float(np.std(v, ddof=1))
    return {"n": n, "mean": mean, "sd": sd, "ci95": bootstrap_mean_ci(v)}


def bootstrap_mean_ci(v) -> list[float]:
    v = np.asarray(v, dtype=float)
    if np.ptp(v) == 0:
        return [float(v[0]), float(v[0])]
    for method in ("BCa", "percentile"):  # BCa is undefined for some degenerate samples
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ci = stats.bootstrap((v,), np.mean, n_resamples=BOOTSTRAP_RESAMPLES,
                                 confidence_level=0.95, method=method,
                                 rng=np.random.default_rng(0)).confidence_interval
        if np.isfinite(ci.low) and np.isfinite(ci.high):
            return [float(ci.low), float(ci.high)]
    return [float("nan"), float("nan")]


def success_rate(k: int, n: int) -> dict:
    """k of n with the exact (Clopper-Pearson) 95 % interval of the rate."""
    if n == 0:
        return {"k": 0, "n": 0, "rate": None, "ci95": None}
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=0.95, method="exact")
    return {"k": int(k), "n": int(n), "rate": k / n, "ci95": [float(ci.low), float(ci.high)]}


def modes_in(results) -> list[str]:
    present = {r["sensing"] for r in results}
    return [m for m in MODES if m in present] + sorted(present - set(MODES))


def summarize_modes(results) -> dict:
    """{mode: {"success": success_rate, metric name: describe(...)}} for every mode present."""
    out = {}
    for mode in modes_in(results):
        rs = [r for r in results if r["sensing"] == mode]
        row = {"success": success_rate(sum(bool(r["success"]) for r in rs), len(rs))}
        for m in METRICS:
            row[m.name] = describe(metric_values(results, mode, m))
        out[mode] = row
    return out


def _fmt(d: dict, digits: int = 1) -> str:
    if d["mean"] is None:
        return "-"
    s = f"{d['mean']:.{digits}f}"
    if d["sd"] is not None:
        s += f" ± {d['sd']:.{digits}f}"
    if d["ci95"] is not None:
        s += f" [{d['ci95'][0]:.{digits}f}, {d['ci95'][1]:.{digits}f}]"
    return s + ("" if d["n"] is None else f" (n={d['n']})")


def _fmt_success(d: dict) -> str:
    if d["rate"] is None:
        return "-"
    return (f"{d['k']}/{d['n']} ({100 * d['rate']:.0f} %, "
            f"[{100 * d['ci95'][0]:.0f}, {100 * d['ci95'][1]:.0f}] %)")


def results_table(results) -> str:
    """The paper's Table I as Markdown: mean ± sample sd [95 % interval] (n)."""
    summary = summarize_modes(results)
    header = ["", "Success [95 % CI]"] + [m.label for m in METRICS]
    rows = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for mode, row in summary.items():
        cells = [mode, _fmt_success(row["success"])]
        cells += [_fmt(row[m.name], 2 if m.name == "real_time_factor" else 1) for m in METRICS]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def results_csv(results) -> str:
    """One row per mode, numbers only (mean, sd, ci low/high, n per metric)."""
    summary = summarize_modes(results)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = ["mode", "successes", "trials", "success_rate", "success_ci_low", "success_ci_high"]
    for m in METRICS:
        cols += [f"{m.name}_{k}" for k in ("mean", "sd", "ci_low", "ci_high", "n")]
    w.writerow(cols)
    blank = lambda v: "" if v is None else v  # noqa: E731
    for mode, row in summary.items():
        s = row["success"]
        line = [mode, s["k"], s["n"], blank(s["rate"]), *(s["ci95"] or ["", ""])]
        for m in METRICS:
            d = row[m.name]
            line += [blank(d["mean"]), blank(d["sd"]), *(d["ci95"] or ["", ""]), d["n"]]
        w.writerow(line)
    return buf.getvalue()


def compare(results, a: str, b: str) -> dict:
    """Mode `a` vs `b`: two-sided Mann-Whitney U per metric (with >= 2 values per side) and
    Fisher's exact test on the success counts."""
    out = {}
    metrics = {m.name: m for m in METRICS}
    for name in TESTED:
        x = metric_values(results, a, metrics[name])
        y = metric_values(results, b, metrics[name])
        if len(x) >= 2 and len(y) >= 2:
            res = stats.mannwhitneyu(x, y, alternative="two-sided")
            out[name] = {"test": "mann_whitney_u", "U": float(res.statistic),
                         "p": float(res.pvalue), f"n_{a}": int(len(x)), f"n_{b}": int(len(y))}
    ka = sum(bool(r["success"]) for r in results if r["sensing"] == a)
    na = sum(1 for r in results if r["sensing"] == a)
    kb = sum(bool(r["success"]) for r in results if r["sensing"] == b)
    nb = sum(1 for r in results if r["sensing"] == b)
    if na and nb:
        table = [[ka, na - ka], [kb, nb - kb]]
        res = stats.fisher_exact(table, alternative="two-sided")
        out["success"] = {"test": "fisher_exact", "table": table, "p": float(res.pvalue),
                          "odds_ratio": float(res.statistic)}
    return out


def significance(results) -> dict:
    """Proximity vs tactile, the paper's comparison (see `compare`)."""
    return compare(results, "proximity", "tactile")


def all_comparisons(results) -> dict:
    """{"a_vs_b": compare(a, b)} for every pair of modes present."""
    return {f"{a}_vs_{b}": compare(results, a, b)
            for a, b in itertools.combinations(modes_in(results), 2)}


def tests_text(comparisons: dict) -> list[str]:
    lines = []
    for pair, tests in comparisons.items():
        for name, t in tests.items():
            if t["test"] == "fisher_exact":
                lines.append(f"{pair}, success counts {t['table']}: Fisher's exact "
                             f"p = {t['p']:.3g}")
            else:
                lines.append(f"{pair}, {name}: Mann-Whitney U = {t['U']:.1f}, "
                             f"p = {t['p']:.3g}")
    return lines


COLORS = {"fiducial": "#2a9d3f", "proximity": "#d62828", "tactile": "#777777"}


def plot_results(results, out_dir: Path, caption: str = "") -> list[Path]:
    """Fig. 4 (means, sample-sd error bars and every trial as a dot), Fig. 5 (pose error over
    time, mean ± sample sd) and the success rates with their exact 95 % intervals.
    `caption` (e.g. the machine and the seed set) goes under each figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    summary = summarize_modes(results)

    def finish(fig, name):
        if caption:
            fig.text(0.01, 0.01, caption, fontsize=6, color="#555555")
        fig.tight_layout(rect=(0, 0.04 if caption else 0, 1, 1))
        p = out_dir / name
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)

    metrics = {m.name: m for m in METRICS}
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
    for ax, name in zip(axes, ("avg_pose_error_mm", "goal_distance_mm", "execution_time_s")):
        m = metrics[name]
        modes = [mode for mode in summary if summary[mode][name]["n"]]
        for i, mode in enumerate(modes):
            d = summary[mode][name]
            ax.bar(i, d["mean"], yerr=d["sd"] or 0.0, capsize=4,
                   color=COLORS.get(mode, "#3366aa"), alpha=0.8)
            v = metric_values(results, mode, m)
            jitter = np.linspace(-0.15, 0.15, len(v)) if len(v) > 1 else np.zeros(1)
            ax.plot(i + jitter, v, "k.", markersize=3)
        ax.set_xticks(range(len(modes)), modes)
        ax.set_title(m.label, fontsize=9)
    finish(fig, "results_bars.png")

    fig, ax = plt.subplots(figsize=(6, 3.4))
    for mode in ("proximity", "tactile"):
        curves = []
        for r in results:
            if r["sensing"] != mode or r.get("first_contact_time_s") is None or "series" not in r:
                continue
            s = r["series"]
            t = np.asarray(s["t"]) - r["first_contact_time_s"]
            e = np.linalg.norm(np.asarray(s["est_xy"]) - np.asarray(s["true_xy"]), axis=1) * 1e3
            keep = t >= 0
            if keep.sum() >= 2:
                curves.append((t[keep], e[keep]))
        if not curves:
            continue
        grid = np.arange(0, max(c[0][-1] for c in curves) + 1e-9, 0.5)
        vals = np.array([np.interp(grid, c[0], c[1], right=np.nan) for c in curves])
        alive = np.sum(np.isfinite(vals), axis=0)
        m = np.nanmean(vals, axis=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sd = np.where(alive >= 2, np.nanstd(vals, axis=0, ddof=1), 0.0)
        ax.plot(grid, m, color=COLORS[mode], label=f"{mode} ({len(curves)} trials)")
        ax.fill_between(grid, m - sd, m + sd, color=COLORS[mode], alpha=0.2)
    ax.set_xlabel("time since first contact (s)")
    ax.set_ylabel("pose error (mm)")
    ax.set_title("mean ± sd over the trials still running", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    finish(fig, "pose_error_over_time.png")

    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    modes = list(summary)
    for i, mode in enumerate(modes):
        s = summary[mode]["success"]
        lo, hi = s["ci95"]
        ax.errorbar(i, 100 * s["rate"], yerr=[[100 * (s["rate"] - lo)], [100 * (hi - s["rate"])]],
                    fmt="o", color=COLORS.get(mode, "#3366aa"), capsize=5)
        ax.annotate(f"{s['k']}/{s['n']}", (i, 100 * s["rate"]), textcoords="offset points",
                    xytext=(8, -3), fontsize=8)
    ax.set_xticks(range(len(modes)), modes)
    ax.set_xlim(-0.5, len(modes) - 0.5)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success (%), exact 95 % CI")
    finish(fig, "success_rates.png")
    return paths


def write_index(out_dir: Path, summary: dict, figures, replays: dict, trial_files) -> Path:
    """`index.html`: the table, the tests, the figures, the replays and every trial's JSON."""
    out_dir = Path(out_dir)
    esc = html.escape
    modes = summary["modes"]
    head = ["mode", "success [95 % CI]"] + [m.label for m in METRICS]
    rows = "".join(
        "<tr>" + f"<td>{esc(mode)}</td><td>{esc(_fmt_success(row['success']))}</td>"
        + "".join(f"<td>{esc(_fmt(row[m.name], 2 if m.name == 'real_time_factor' else 1))}"
                  "</td>" for m in METRICS) + "</tr>"
        for mode, row in modes.items())
    tests = "".join(f"<li>{esc(line)}</li>" for line in tests_text(summary["comparisons"]))
    tests += "".join(f"<li>{esc(mode)} outcomes: {esc(text)}</li>"
                     for mode, text in (summary.get("outcomes") or {}).items())
    figs = "".join(f'<p><img src="{esc(Path(p).name)}" style="max-width:100%"></p>'
                   for p in figures)
    reps = "".join(f'<li><a href="{esc(Path(p).relative_to(out_dir).as_posix())}">'
                   f"{esc(mode)} replay</a></li>" for mode, p in replays.items())
    trials = "".join(f'<li><a href="{esc(Path(p).relative_to(out_dir).as_posix())}">'
                     f"{esc(Path(p).name)}</a></li>" for p in trial_files)
    machine = summary.get("machine", {})
    doc = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>drake-hand experiment</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 6px;font-size:13px}}
</style></head><body>
<h1>drake-hand {esc(summary.get('title', 'experiment'))}</h1>
<p>{esc(summary['seed_set_description'])}; scenario {esc(summary['scenario'])}
(hash {esc(summary['scenario_hash'][:12])}); machine {esc(str(machine.get('cpu')))},
{esc(str(machine.get('cores')))} cores; commit {esc(str(machine.get('git_commit')))}.</p>
<p>Mean ± sample sd [95 % bootstrap interval of the mean] (n); success with its exact
(Clopper-Pearson) 95 % interval. Goal distance and execution time over successful trials
(the paper's definitions); "Goal dist., all" over every trial.</p>
<table><tr>{''.join(f'<th>{esc(h)}</th>' for h in head)}</tr>{rows}</table>
<h2>Tests</h2><ul>{tests}</ul>
<h2>Figures</h2>{figs}
<h2>Replays</h2><ul>{reps or '<li>none written</li>'}</ul>
<h2>Trials</h2><ul>{trials}</ul>
<p><a href="summary.json">summary.json</a> · <a href="table.md">table.md</a> ·
<a href="table.csv">table.csv</a></p>
</body></html>
"""
    p = out_dir / "index.html"
    p.write_text(doc)
    return p


def by_shape(results) -> list[dict]:
    """Copies of generalization results grouped as "mode / shape" (for a per-shape table)."""
    return [dict(r, sensing=f"{r['sensing']} / {r['task']['shape']}") for r in results
            if r.get("task")]


def write_report(out_dir: Path, jobs, results, seed_set, scenario_label: str, base_hash: str,
                 engine: str, load_before, max_time=None, title: str = "experiment",
                 goal_xy=None) -> dict:
    """Writes table.md, table.csv, tests.md, the figures, summary.json and index.html for
    `results` (in `jobs`' order) and returns the summary. `goal_xy` (m) stands in for results
    that do not record their goal (files written before trials recorded it)."""
    import os

    if goal_xy is not None:
        results = [r if "goal_xy" in r else dict(r, goal_xy=list(goal_xy)) for r in results]

    from drake_hand.experiments.failures import failure_counts, outcome_texts
    from drake_hand.experiments.machine import machine_info

    out_dir = Path(out_dir)
    machine = machine_info()
    # where the TRIALS ran (each file records it), not where this report is written
    ran = [r["machine"] for r in results if r.get("machine")] or [machine]
    cpus = sorted({f"{m.get('cpu')}, {m.get('cores')} cores" for m in ran})
    commits = sorted({str(m.get("git_commit"))[:10] for m in ran})
    caption = (f"{seed_set.describe()}; {' / '.join(cpus)}; commit {', '.join(commits)}")
    table = results_table(results)
    comparisons = all_comparisons(results)
    failures = failure_counts(results)
    shapes = by_shape(results)
    shape_table = results_table(shapes) if shapes else None
    figures = plot_results(results, out_dir, caption=caption)
    md = table + "\n"
    if shape_table:
        md += "\nBy shape:\n\n" + shape_table + "\n"
    (out_dir / "table.md").write_text(md)
    (out_dir / "table.csv").write_text(results_csv(results))
    test_lines = tests_text(comparisons)
    outcomes = outcome_texts(results, counts=failures)
    failure_lines = [f"{mode}: {text}" for mode, text in outcomes.items()]
    consistency = consistency_summary(results)
    (out_dir / "tests.md").write_text(
        "".join(f"- {line}\n" for line in test_lines)
        + "\nOutcomes (experiments/failures.py):\n\n"
        + "".join(f"- {line}\n" for line in failure_lines)
        + ("\nEstimate consistency (experiments/metrics.py):\n\n"
           + "".join(f"- {line}\n" for line in consistency_lines(consistency))
           if consistency else ""))
    replay_paths = {j.sensing: Path(j.replay_path) for j in jobs
                    if j.replay_path and Path(j.replay_path).is_file()}
    summary = {
        "title": title, "scenario": scenario_label, "scenario_hash": base_hash,
        "scenario_hash_by_trial": {Path(j.result_path).stem: j.scenario_hash for j in jobs},
        "seed_set": seed_set.name, "seeds": list(seed_set.seeds),
        "seed_set_description": seed_set.describe(),
        "modes": summarize_modes(results), "comparisons": comparisons,
        "failure_causes": failures, "outcomes": outcomes, "estimate_consistency": consistency,
        "by_shape": summarize_modes(shapes) if shapes else None,
        "table_markdown": table, "table_by_shape_markdown": shape_table, "tests": test_lines,
        "mann_whitney_u": comparisons.get("proximity_vs_tactile", {}),
        "machine": machine, "trials_ran_on": cpus, "trials_commits": commits,
        "loadavg_before": list(load_before),
        "loadavg_after": list(os.getloadavg()), "engine": engine, "max_time": max_time,
        "figures": [p.name for p in figures],
        "replays": {k: v.relative_to(out_dir).as_posix() for k, v in replay_paths.items()},
        "trials": [{k: v for k, v in r.items() if k != "series"} for r in results],
    }
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    write_index(out_dir, summary, figures, replay_paths, [Path(j.result_path) for j in jobs])
    return summary


def consistency_summary(results) -> dict:
    """{mode: {"trials", "error_to_spread_median", "error_outside_99_fraction"}}: the medians over
    a mode's trials of their estimate-consistency metrics (`metrics.estimate_consistency`,
    recomputed from each trial's series, so older trial files count too); modes without a
    spread (fiducial) are left out."""
    from drake_hand.experiments.metrics import estimate_consistency

    per_mode: dict = {}
    for r in results:
        s = r.get("series", {})
        c = estimate_consistency(s.get("t", []), s.get("true_xy", []), s.get("est_xy", []),
                                 s.get("est_std", []), r.get("first_contact_time_s"))
        if r.get("sensing") != "fiducial" and c["error_to_spread_median"] is not None:
            per_mode.setdefault(r["sensing"], []).append(c)
    return {mode: {"trials": len(cs),
                   "error_to_spread_median": float(np.median(
                       [c["error_to_spread_median"] for c in cs])),
                   "error_outside_99_fraction": float(np.median(
                       [c["error_outside_99_fraction"] for c in cs]))}
            for mode, cs in per_mode.items()}


def consistency_lines(summary: dict) -> list[str]:
    return [f"{mode}: error / spread {v['error_to_spread_median']:.2f} (0.83 when the spread "
            f"covers the error), {v['error_outside_99_fraction']:.0%} of samples outside the "
            f"99 % ellipse (1 % when it does); medians over {v['trials']} trials"
            for mode, v in summary.items()]


def rebuild_report(out_dir: Path, title: str = "experiment", goal_xy=None) -> dict:
    """The report of every trial file in `out_dir/trials` (e.g. a run cut short, or files
    gathered from several machines); replays are those in `out_dir/replays`."""
    from types import SimpleNamespace

    from drake_hand.experiments.seeds import SeedSet, classify

    out_dir = Path(out_dir)
    files = sorted((out_dir / "trials").glob("*.json"))
    if not files:
        raise FileNotFoundError(f"no trial files in {out_dir / 'trials'}")
    results = load_results(files)
    order = {m: i for i, m in enumerate(MODES)}
    pairs = sorted(zip(files, results), key=lambda fr: (order.get(fr[1]["sensing"], 99),
                                                        fr[1]["seed"]))
    files, results = [f for f, _ in pairs], [r for _, r in pairs]
    jobs = []
    for f, r in pairs:
        replay = out_dir / "replays" / f"{r['sensing']}_{r['seed']}.html"
        jobs.append(SimpleNamespace(sensing=r["sensing"], result_path=str(f),
                                    scenario_hash=r.get("scenario_hash"),
                                    replay_path=str(replay) if replay.is_file() else None))
    seeds = tuple(sorted({r["seed"] for r in results}))
    names = {r.get("seed_set") for r in results}
    seed_set = SeedSet(names.pop() if len(names) == 1 else classify(seeds), seeds)
    hashes = {r.get("scenario_hash") for r in results}
    return write_report(out_dir, jobs, results, seed_set, str(out_dir),
                        hashes.pop() if len(hashes) == 1 else "several", "rebuilt report",
                        (float("nan"),) * 3, title=title, goal_xy=goal_xy)


def load_results(paths) -> list[dict]:
    return [json.loads(Path(p).read_text()) for p in paths]
