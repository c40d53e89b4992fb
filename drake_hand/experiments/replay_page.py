"""A trial's Meshcat replay page that explains itself: a colour legend, the trial's result, and
the simulated time, phase and errors, live as the animation plays or is scrubbed.

`with_legend(html, result)` adds to Meshcat's StaticHtml page (its own animation untouched):

- a legend box (bottom left): the layers' colours (the same constants the visualizers draw
  with) and, when a trial result is given, its sensing mode, seed, outcome and errors;
- when the result has its time `series` (experiments/trial.py), a live box (top left), the
  series' values as JSON (`replay_values`, one row per recorded sample, downsampled to at most
  `MAX_REPLAY_SAMPLES`) and a script that, every animation frame, reads the animation clock
  and shows the sample nearest to it.

The animation clock. Meshcat's page holds a global `viewer` (`var viewer = new
MeshCat.Viewer(...)` in Drake's meshcat.html) whose `viewer.animator` (meshcat's `Animator`)
keeps the playback time in seconds in `animator.time`: `update()` sets it each frame while
playing (`display_progress`, the largest `action.time` of its three.js AnimationMixer
actions), and the "time" slider of the Animations folder is bound to that same field (dragging
it calls `seek`). Drake records a pose set at simulated time t (`time_in_recording`) in frame
floor(t * fps) (MeshcatAnimation::frame) and publishes key times as frame numbers with the
clip's `fps`; three.js's AnimationClip.parse scales them by 1 / fps, so the animation time is
the simulated time, on a grid of 1 / fps (the trial records at 15 fps: a frame shows the last
pose published within its 67 ms). When `viewer.animator.time` is missing, or no animation is
loaded, the box says so and shows no values.
"""

from __future__ import annotations

import html as _html
import json
import math

import numpy as np

MAX_REPLAY_SAMPLES = 2000  # rows of the embedded series (a 60 s trial has ~700 at 0.1 s)
PHASE_NAMES = ("approach", "manipulation (MPPI)")  # TrialSeries.phase 0, 1


def _css(rgba) -> str:
    r, g, b = (round(255 * v) for v in (rgba.r(), rgba.g(), rgba.b()))
    return f"rgb({r},{g},{b})"


def legend_items() -> list[tuple[str, str]]:
    from pydrake.geometry import Rgba

    from drake_hand.control.visualization import BRAKED_JOINT_RGBA, FREE_JOINT_RGBA
    from drake_hand.hand.models import OBJECT_RGBA
    from drake_hand.station.visualization import (
        BEAM_RGBA, ESTIMATE_RGBA, GOAL_RGBA, PARTICLE_RGBA)

    return [
        (_css(Rgba(*OBJECT_RGBA)), "object, ground truth"),
        (_css(ESTIMATE_RGBA), "object, estimate (particle filter)"),
        (_css(PARTICLE_RGBA), "particles"),
        (_css(GOAL_RGBA), "goal"),
        (_css(BEAM_RGBA), "ToF beams (module to hit point)"),
        (_css(FREE_JOINT_RGBA), "free joints (brake off)"),
        (_css(BRAKED_JOINT_RGBA), "braked joints"),
    ]


def config_labels() -> dict[str, str]:
    """Brake configuration index (TrialSeries.config) -> its free joints, e.g. "left_j0 +
    right_j2 free" (rollout.BRAKE_CONFIGS, 1 = braked)."""
    from drake_hand.control.rollout import BRAKE_CONFIGS
    from drake_hand.hand.plant import JOINT_NAMES

    return {str(k): " + ".join(n for n, b in zip(JOINT_NAMES, brakes) if b < 0.5) + " free"
            for k, brakes in enumerate(BRAKE_CONFIGS)}


def _finite(a: np.ndarray) -> list:
    """`a` as nested lists with NaN and infinities as None (JSON has no NaN: the box shows n/a)."""
    return np.where(np.isfinite(a), a, None).tolist()


def _success_axis(result: dict) -> str | None:
    """The trial's task.success_axis; for results recorded without it, "x" when the final
    distance along x differs from the planar one (they are equal only for "xy")."""
    if result.get("success_axis"):
        return result["success_axis"]
    h, p = result.get("final_horizontal_error_mm"), result.get("final_goal_distance_mm")
    if h is None or p is None:
        return None
    return "x" if abs(h - p) > 1e-6 else "xy"


def replay_values(result: dict | None, max_samples: int = MAX_REPLAY_SAMPLES) -> dict | None:
    """What the live box shows, one entry per recorded sample (every k-th when the series has
    more than `max_samples`, always keeping the last), from `result["series"]`; None without a
    series. Lengths mm, times s; a key is None when the series or result lacks what it needs.

    t: sample times; phase: 0 approach, 1 manipulation; pose_error_mm: |est_xy - true_xy|
    (in fiducial mode the "estimate" is the ground truth plus noise, so `pose_error_label`
    says it is the reading's error); goal_mm: planar distance of the true object to the goal;
    goal_test_mm: the distance the success test uses (|dx| for task.success_axis "x"); est_std_mm:
    the estimate's standard deviation (x, y); config: the brake configuration (-1 before MPPI);
    ess: the filter's effective sample size; beams_on_object: beams whose expected reading at the
    estimate ends on the object (-1 unknown)."""
    from drake_hand.experiments.metrics import goal_errors

    s = (result or {}).get("series") or {}
    t = np.asarray(s.get("t") or [], float)
    n = len(t)
    if n == 0:
        return None
    step = max(1, math.ceil(n / max_samples))
    idx = np.unique(np.r_[np.arange(0, n, step), n - 1])

    def column(key, width=None):
        v = s.get(key)
        if v is None or len(v) != n:
            return None
        a = np.asarray(v, float)
        return a.reshape(n, width)[idx] if width else a[idx]

    def mm(a):
        return None if a is None else _finite(np.round(a * 1e3, 2))

    true_xy, est_xy = column("true_xy", 2), column("est_xy", 2)
    std = column("est_std", 2)
    sensing = (result or {}).get("sensing")
    goal = (result or {}).get("goal_xy")
    axis = _success_axis(result or {})
    goal_mm = goal_test_mm = None
    if true_xy is not None and goal is not None:
        horiz, planar = goal_errors(true_xy, goal, axis or "x")
        goal_mm = mm(planar)
        goal_test_mm = mm(horiz) if axis == "x" else None
    err = (np.linalg.norm(est_xy - true_xy, axis=1) if true_xy is not None
           and est_xy is not None else None)
    ints = {k: None if (c := column(k)) is None else c.astype(int).tolist()
            for k in ("phase", "config", "beams_on_object")}
    ess = column("ess")
    return {
        "sensing": sensing,
        "samples": int(n),
        "t": np.round(t[idx], 3).tolist(),
        "phase": ints["phase"],
        "phase_names": list(PHASE_NAMES),
        "pose_error_mm": mm(err),
        "pose_error_label": ("fiducial reading error (ground truth + noise, not scored)"
                             if sensing == "fiducial" else "estimate pose error"),
        "goal_mm": goal_mm,
        "goal_test_mm": goal_test_mm,
        "success_distance_mm": (result or {}).get("success_distance_mm"),
        "est_std_mm": mm(std),
        "config": ints["config"],
        "config_labels": config_labels() if ints["config"] is not None else None,
        "ess": None if ess is None or sensing == "fiducial" else _finite(np.round(ess, 1)),
        "beams_on_object": None if sensing == "fiducial" else ints["beams_on_object"],
        "first_contact_time_s": (result or {}).get("first_contact_time_s"),
    }


# The live box's script. Its pure functions (no DOM) are on globalThis.drakeHandReplay so a test
# can run them in node; the DOM part runs only in a page.
OVERLAY_JS = r"""
(function () {
  "use strict";
  // Index of the sample nearest to `time` in the ascending `t`; -1 if there is none.
  function nearestIndex(t, time) {
    const n = t.length;
    if (!n || typeof time !== "number" || !isFinite(time)) return -1;
    if (time <= t[0]) return 0;
    if (time >= t[n - 1]) return n - 1;
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (t[mid] <= time) lo = mid; else hi = mid;
    }
    return (time - t[lo] <= t[hi] - time) ? lo : hi;
  }
  // Meshcat's animation clock: viewer.animator.time (s), set while playing and by the slider.
  function animationClock(w) {
    const a = w && w.viewer && w.viewer.animator;
    if (!a) return {ok: false, why: "the page has no Meshcat viewer.animator"};
    if (typeof a.time !== "number" || !isFinite(a.time) || !Array.isArray(a.actions))
      return {ok: false, why: "viewer.animator.time is not a number"};
    if (!a.actions.length) return {ok: false, loading: true, why: "no animation is loaded"};
    // While playing, Animator.update sets time to its actions' latest time: a clock that
    // disagrees with them is not the one playing the scene.
    const times = a.actions.map((x) => x && x.time).filter((x) => typeof x === "number");
    if (a.playing && times.length && Math.abs(Math.max(...times) - a.time) > 0.25)
      return {ok: false, why: "viewer.animator.time (" + a.time.toFixed(2) +
              " s) disagrees with its actions (" + Math.max(...times).toFixed(2) + " s)"};
    return {ok: true, time: a.time, playing: !!a.playing,
            duration: typeof a.duration === "number" ? a.duration : null};
  }
  // The values of the sample nearest to `time` (s); ok false when `time` is outside the series.
  function valuesAt(S, time) {
    const i = nearestIndex(S.t, time);
    const t0 = S.t[0], t1 = S.t[S.t.length - 1], slack = 0.5;
    if (i < 0 || time < t0 - slack || time > t1 + slack)
      return {ok: false, why: "animation time " + Number(time).toFixed(2) +
              " s is outside the recorded series (" + t0.toFixed(2) + " to " +
              t1.toFixed(2) + " s)"};
    const at = (k) => (S[k] ? S[k][i] : null);
    const cfg = at("config");
    const ph = at("phase");
    return {
      ok: true, index: i, sample_t: S.t[i],
      phase: ph === null ? null : (S.phase_names[ph] || String(ph)),
      pose_error_mm: at("pose_error_mm"), goal_mm: at("goal_mm"),
      goal_test_mm: at("goal_test_mm"), est_std_mm: at("est_std_mm"),
      config: cfg,
      config_label: cfg === null ? null :
        (cfg < 0 ? "none chosen yet (the approach frees joints by script)" :
         ((S.config_labels && S.config_labels[String(cfg)]) || String(cfg))),
      ess: at("ess"),
      beams_on_object: at("beams_on_object"),
    };
  }
  function fmt(v, unit) { return (v === null || v === undefined) ? "n/a" : v.toFixed(1) + unit; }
  // The box's lines for clock `c` (animationClock) and values `v` (valuesAt).
  function lines(S, c, v) {
    const out = ["t = " + c.time.toFixed(2) + " s simulated" + (c.playing ? "" : " (paused)")];
    if (c.duration !== null && Math.abs(c.duration - S.t[S.t.length - 1]) > 1.0)
      out.push("warning: the animation lasts " + c.duration.toFixed(1) + " s, the series " +
               S.t[S.t.length - 1].toFixed(1) + " s; values may not match the scene");
    if (!v.ok) { out.push(v.why + ": no values shown"); return out; }
    out.push("values of the sample at " + v.sample_t.toFixed(2) + " s");
    if (v.phase !== null)
      out.push("phase: " + v.phase + (typeof S.first_contact_time_s === "number" ?
               "; first contact at " + S.first_contact_time_s.toFixed(1) + " s" : ""));
    if (v.pose_error_mm !== null) out.push(S.pose_error_label + ": " + fmt(v.pose_error_mm, " mm"));
    if (v.est_std_mm !== null)
      out.push("estimate std (x, y): " + fmt(v.est_std_mm[0], "") + ", " +
               fmt(v.est_std_mm[1], " mm"));
    if (v.goal_mm !== null) {
      let g = "object to goal: " + fmt(v.goal_mm, " mm");
      if (v.goal_test_mm !== null) g += " (along x " + fmt(v.goal_test_mm, " mm") + ")";
      if (S.success_distance_mm !== null && S.success_distance_mm !== undefined)
        g += "; success below " + S.success_distance_mm.toFixed(1) + " mm" +
             (v.goal_test_mm !== null ? " along x" : "");
      out.push(g);
    }
    if (v.config_label !== null) out.push("brake configuration: " + v.config_label);
    if (v.ess !== null) out.push("effective sample size: " + v.ess.toFixed(0));
    if (v.beams_on_object !== null && v.beams_on_object >= 0)
      out.push("beams expected on the object: " + v.beams_on_object);
    return out;
  }
  const api = {nearestIndex, animationClock, valuesAt, lines};
  globalThis.drakeHandReplay = api;
  if (typeof document === "undefined") return;
  const box = document.getElementById("drake-hand-live");
  const data = document.getElementById("drake-hand-series");
  if (!box || !data) return;
  let S = null;
  try { S = JSON.parse(data.textContent); } catch (e) {
    box.textContent = "the embedded series does not parse: " + e; return;
  }
  const started = Date.now();
  let shown = null;
  function frame() {
    let text;
    try {
      const c = animationClock(window);
      if (!c.ok) {
        text = (c.loading && Date.now() - started < 10000) ? "waiting for the animation ..."
          : "animation clock not found (" + c.why + "): no values shown";
      } else {
        text = lines(S, c, valuesAt(S, c.time)).join("\n");
      }
    } catch (e) {
      text = "overlay error: " + e + ": no values shown";
    }
    if (text !== shown) { box.textContent = text; shown = text; }
    requestAnimationFrame(frame);
  }
  requestAnimationFrame(frame);
})();
"""


def _json_for_script(data) -> str:
    """JSON safe inside <script> (no "</" to end the element early)."""
    return json.dumps(data, separators=(",", ":")).replace("</", "<\\/")


def with_legend(page: str, result: dict | None = None) -> str:
    """`page` (Meshcat's StaticHtml) with the legend box and, when `result` has a series, the
    live box, the series and its script added before </body>."""
    esc = _html.escape
    rows = "".join(f'<div><span style="display:inline-block;width:12px;height:12px;'
                   f'background:{c};margin-right:6px"></span>{esc(label)}</div>'
                   for c, label in legend_items())
    info = ""
    if result is not None:
        def f(key, unit, fmt="{:.1f}"):
            v = result.get(key)
            return "n/a" if v is None else fmt.format(v) + unit

        info = (f"<hr><div>{esc(str(result.get('sensing')))}, seed {esc(str(result.get('seed')))}"
                f" ({esc(str(result.get('seed_set', '')))}): "
                f"{'success' if result.get('success') else 'no success'}</div>"
                f"<div>avg pose error {f('avg_pose_error_mm', ' mm')}; final goal distance "
                f"{f('final_goal_distance_mm', ' mm')}; execution time "
                f"{f('execution_time_s', ' s')} from first contact at "
                f"{f('first_contact_time_s', ' s')}</div>")
    box = ('<div id="drake-hand-legend" style="position:fixed;left:8px;bottom:8px;z-index:10;'
           'background:rgba(255,255,255,0.85);font:12px sans-serif;padding:6px 8px;'
           f'border:1px solid #999;max-width:360px">{rows}{info}'
           '<div style="color:#666">Play, pause or scrub (the time slider) the animation under '
           'Open Controls, Animations (top right).</div></div>')
    values = replay_values(result)
    if values is not None:
        box += ('<div id="drake-hand-live" style="position:fixed;left:8px;top:8px;z-index:10;'
                'background:rgba(255,255,255,0.85);font:12px sans-serif;padding:6px 8px;'
                'border:1px solid #999;max-width:420px;white-space:pre-line">'
                'no script: the live values need JavaScript</div>'
                f'<script type="application/json" id="drake-hand-series">'
                f'{_json_for_script(values)}</script>'
                f'<script id="drake-hand-overlay">{OVERLAY_JS}</script>')
    i = page.rfind("</body>")
    return page[:i] + box + page[i:] if i >= 0 else page + box
