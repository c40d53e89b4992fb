"""The replay page's live box: the series it embeds, its script (run in node when available)
and the Meshcat animation clock it reads."""

from __future__ import annotations

import base64
import dataclasses as dc
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from drake_hand.experiments.metrics import TrialSeries
from drake_hand.experiments.replay_page import (
    MAX_REPLAY_SAMPLES, OVERLAY_JS, legend_items, replay_values, with_legend)

PAGE = "<html><body><div id='meshcat-pane'></div></body></html>"
GOAL = [0.045, 0.045]
NODE = shutil.which("node")


def _result(n=80, sensing="proximity", period=0.1):
    """A trial result whose series is recorded the way run_trial records it (TrialSeries)."""
    rng = np.random.default_rng(3)
    s = TrialSeries()
    for k in range(n):
        t = round(k * period, 9)
        true = np.array([-0.045 + 0.001 * k, 0.045 + 0.0002 * k])
        est = true + rng.normal(0, 0.002, 2)
        mppi = t >= 3.0
        s.append(t, true, est, [0.004 - 1e-5 * k, 0.003], mppi, config=k % 9, decision_ms=5.0)
        s.append_estimator(900.0 - k, k % 7 if k else -1)
    return {"sensing": sensing, "seed": 10000, "seed_set": "evaluation", "success": False,
            "goal_xy": GOAL, "success_axis": "x", "success_distance_mm": 1.0,
            "avg_pose_error_mm": 2.0, "final_goal_distance_mm": 10.0,
            "execution_time_s": 5.0, "first_contact_time_s": 3.0, "series": dc.asdict(s)}


def _embedded(page):
    m = re.search(r'<script type="application/json" id="drake-hand-series">(.*?)</script>',
                  page, re.S)
    assert m, "no embedded series"
    return json.loads(m.group(1))


def _overlay_js(page):
    m = re.search(r'<script id="drake-hand-overlay">(.*?)</script>', page, re.S)
    assert m, "no overlay script"
    return m.group(1)


def test_page_embeds_the_recorded_series():
    r = _result()
    page = with_legend(PAGE, r)
    S = _embedded(page)
    s = r["series"]
    k = 42  # t = 4.2 s, in MPPI
    assert S["t"][k] == pytest.approx(s["t"][k]) == pytest.approx(4.2)
    err = np.linalg.norm(np.subtract(s["est_xy"][k], s["true_xy"][k])) * 1e3
    assert S["pose_error_mm"][k] == pytest.approx(err, abs=0.005)
    d = np.subtract(s["true_xy"][k], GOAL) * 1e3
    assert S["goal_mm"][k] == pytest.approx(np.hypot(*d), abs=0.005)
    assert S["goal_test_mm"][k] == pytest.approx(abs(d[0]), abs=0.005)  # success_axis x
    assert S["est_std_mm"][k] == pytest.approx(np.multiply(s["est_std"][k], 1e3), abs=0.005)
    assert S["phase"][k] == 1 and S["phase"][10] == 0  # MPPI from 3 s
    assert S["phase_names"][1].startswith("manipulation")
    assert S["config"][k] == k % 9 and S["config"][10] == -1  # TrialSeries: -1 before MPPI
    # configuration 6 (42 % 9) frees joint 6 // 3 of the left finger and 6 % 3 of the right
    assert S["config_labels"]["6"] == "left_j2 + right_j0 free"
    assert S["ess"][k] == pytest.approx(900.0 - k) and S["beams_on_object"][k] == k % 7
    assert S["success_distance_mm"] == 1.0 and S["pose_error_label"] == "estimate pose error"


def test_page_has_the_live_box_and_its_script_before_body_end():
    page = with_legend(PAGE, _result())
    end = page.index("</body>")
    for marker in ('id="drake-hand-legend"', 'id="drake-hand-live"',
                   'id="drake-hand-series"', 'id="drake-hand-overlay"'):
        assert 0 <= page.index(marker) < end, marker
    js = _overlay_js(page)
    assert js == OVERLAY_JS and "viewer.animator" in js and "requestAnimationFrame" in js
    assert "animation clock not found" in js  # what the box says without the clock
    assert all(label in page for _, label in legend_items())
    assert "proximity, seed 10000 (evaluation): no success" in page


def test_page_without_a_series_still_has_the_legend():
    for result in (None, {"sensing": "proximity", "seed": 1, "success": True},
                   {**_result(), "series": {"t": []}}):
        page = with_legend(PAGE, result)
        assert 'id="drake-hand-legend"' in page and page.index("drake-hand-legend") < page.index(
            "</body>")
        assert all(label in page for _, label in legend_items())
        assert "drake-hand-live" not in page and "drake-hand-overlay" not in page
    assert replay_values(None) is None


def test_long_series_are_downsampled_keeping_the_last_sample():
    n = 2 * MAX_REPLAY_SAMPLES + 5
    r = _result(n=n, period=0.01)
    S = replay_values(r)
    assert len(S["t"]) <= MAX_REPLAY_SAMPLES and S["samples"] == n
    assert S["t"][-1] == pytest.approx(r["series"]["t"][-1])
    assert all(len(S[k]) == len(S["t"]) for k in ("phase", "pose_error_mm", "goal_mm",
                                                   "est_std_mm", "config", "ess"))
    # a kept row still holds its own sample's values
    s = r["series"]
    j = int(np.argmin(np.abs(np.asarray(s["t"]) - S["t"][100])))
    err = np.linalg.norm(np.subtract(s["est_xy"][j], s["true_xy"][j])) * 1e3
    assert S["pose_error_mm"][100] == pytest.approx(err, abs=0.005)


def test_fiducial_labels_its_error_as_a_reading_and_has_no_filter_values():
    S = replay_values(_result(sensing="fiducial"))
    assert "fiducial reading" in S["pose_error_label"] and S["pose_error_mm"] is not None
    assert S["ess"] is None and S["beams_on_object"] is None


def test_results_without_success_axis_infer_it_from_the_final_distances():
    r = _result()
    del r["success_axis"]
    r["final_horizontal_error_mm"], r["final_goal_distance_mm"] = 3.0, 5.0
    assert replay_values(r)["goal_test_mm"] is not None  # x differs from planar: axis x
    r["final_horizontal_error_mm"] = 5.0
    assert replay_values(r)["goal_test_mm"] is None  # equal: planar (xy), one distance


def test_non_finite_values_become_null_so_the_page_json_parses():
    r = _result()
    r["series"]["est_xy"][5] = [float("nan"), 0.0]
    r["series"]["est_std"][6] = [float("inf"), 0.001]
    S = _embedded(with_legend(PAGE, r))  # JSON.parse (unlike json.loads) rejects NaN
    assert S["pose_error_mm"][5] is None and S["est_std_mm"][6] == [None, 1.0]
    assert "NaN" not in json.dumps(S) and "Infinity" not in json.dumps(S)


def test_series_lacking_keys_leave_them_out():
    r = _result()
    for key in ("est_std", "config", "ess", "beams_on_object"):
        del r["series"][key]
    S = replay_values(r)
    assert S["est_std_mm"] is None and S["config"] is None and S["config_labels"] is None
    assert S["ess"] is None and S["pose_error_mm"] is not None


# ------------------------------------------------------------------ the script, in node
def _node(script: str):
    out = subprocess.run([NODE, "-e", script], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.skipif(NODE is None, reason="no node on this machine")
def test_script_lookup_in_node_matches_the_series():
    r = _result()
    page = with_legend(PAGE, r)
    S = _embedded(page)
    got = _node(_overlay_js(page) + f"""
const R = globalThis.drakeHandReplay, S = {json.dumps(S)};
const clock = (t, duration) => R.animationClock(
    {{viewer: {{animator: {{time: t, actions: [{{}}], playing: true, duration: duration}}}}}});
console.log(JSON.stringify({{
  idx: [0, 0.04, 0.06, 4.2, 4.26, 7.9, 100].map(t => R.nearestIndex(S.t, t)),
  v: R.valuesAt(S, 4.23), out: R.valuesAt(S, 9.0), before: R.valuesAt(S, -1.0),
  lines: R.lines(S, clock(4.23, 7.9), R.valuesAt(S, 4.23)),
  mismatch: R.lines(S, clock(4.23, 20.0), R.valuesAt(S, 4.23)),
  nowin: R.animationClock({{}}), empty: R.animationClock({{viewer: {{animator: {{time: 0,
      actions: []}}}}}}), nan: R.animationClock({{viewer: {{animator: {{time: "x",
      actions: [{{}}]}}}}}}), ok: clock(4.23, 7.9),
  stale: R.animationClock({{viewer: {{animator: {{time: 1.0, playing: true,
      actions: [{{time: 3.0}}, {{time: 2.0}}]}}}}}}),
  agree: R.animationClock({{viewer: {{animator: {{time: 3.0, playing: true,
      actions: [{{time: 3.0}}, {{time: 2.0}}]}}}}}}),
  ended: R.animationClock({{viewer: {{animator: {{time: 7.9, playing: false,
      actions: [{{time: 0.0}}]}}}}}})}}));
""")
    assert got["idx"] == [0, 0, 1, 42, 43, 79, 79]
    v, s = got["v"], r["series"]
    assert v["ok"] and v["index"] == 42 and v["sample_t"] == pytest.approx(4.2)
    err = np.linalg.norm(np.subtract(s["est_xy"][42], s["true_xy"][42])) * 1e3
    assert v["pose_error_mm"] == pytest.approx(err, abs=0.005)
    assert v["phase"] == "manipulation (MPPI)" and v["config"] == 6
    assert v["config_label"] == "left_j2 + right_j0 free"
    assert not got["out"]["ok"] and "outside the recorded series" in got["out"]["why"]
    assert not got["before"]["ok"]
    text = "\n".join(got["lines"])
    assert text.startswith("t = 4.23 s simulated")
    assert f"estimate pose error: {err:.1f} mm" in text
    assert "phase: manipulation (MPPI); first contact at 3.0 s" in text
    assert "brake configuration: left_j2 + right_j0 free" in text
    assert "success below 1.0 mm along x" in text
    assert any("warning" in line for line in got["mismatch"])
    assert not any("warning" in line for line in got["lines"])
    assert got["nowin"] == {"ok": False, "why": "the page has no Meshcat viewer.animator"}
    assert not got["empty"]["ok"] and got["empty"]["loading"]
    assert not got["nan"]["ok"] and got["ok"]["ok"] and got["ok"]["time"] == 4.23
    # playing, the clock must agree with the actions' latest time; once ended (paused, actions
    # reset to 0 while the scene keeps the last pose) the clock alone counts
    assert not got["stale"]["ok"] and "disagrees" in got["stale"]["why"]
    assert got["agree"]["ok"] and got["ended"]["ok"] and got["ended"]["time"] == 7.9


@pytest.mark.skipif(NODE is None, reason="no node on this machine")
def test_script_fills_the_box_each_frame_or_says_the_clock_is_missing():
    """The script's page part, run in node against a stand-in document, window and
    requestAnimationFrame."""
    page = with_legend(PAGE, _result())
    S = _embedded(page)
    got = _node(f"""
const boxes = {{"drake-hand-live": {{textContent: ""}},
               "drake-hand-series": {{textContent: {json.dumps(json.dumps(S))}}}}};
globalThis.document = {{getElementById: id => boxes[id] || null}};
globalThis.window = globalThis;
let pending = null;
globalThis.requestAnimationFrame = f => {{ pending = f; }};
""" + _overlay_js(page) + """
const shown = [];
const step = () => {
  const f = pending; pending = null; f(); shown.push(boxes["drake-hand-live"].textContent);
};
step();                                   // no viewer yet
window.viewer = {animator: {time: 0, actions: [{}], playing: false, duration: 7.9}};
window.viewer.animator.time = 2.0; step();  // scrubbed to 2 s, paused
window.viewer.animator.time = 5.5; window.viewer.animator.playing = true; step();
window.viewer = {}; step();               // the clock is gone
console.log(JSON.stringify(shown));
""")
    assert got[0].startswith("animation clock not found (the page has no Meshcat")
    assert got[1].startswith("t = 2.00 s simulated (paused)") and "phase: approach" in got[1]
    assert got[2].startswith("t = 5.50 s simulated\n") and "manipulation" in got[2]
    assert got[3].startswith("animation clock not found") and "mm" not in got[3]


# ------------------------------------------------------------------ Meshcat's own page
def test_meshcat_page_has_the_clock_the_script_reads_and_frames_are_simulated_time():
    """Drake's StaticHtml defines the global `viewer` whose `animator.time` the script reads
    (meshcat's Animator: display_progress while playing, the "time" slider), and a pose set at
    time t is keyed at frame floor(t * fps) with the clip's fps, i.e. at t on the frame grid."""
    msgpack = pytest.importorskip("msgpack")
    from pydrake.geometry import Meshcat, Rgba, Sphere
    from pydrake.math import RigidTransform

    meshcat = Meshcat()
    meshcat.SetObject("/drake/s", Sphere(0.01), Rgba(1, 0, 0, 1))
    fps = 15.0
    meshcat.StartRecording(frames_per_second=fps)
    times = [0.0, 0.1, 0.2, 0.35, 1.0]
    for t in times:
        meshcat.SetTransform("/drake/s", RigidTransform([t, 0, 0]), t)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    page = meshcat.StaticHtml()
    assert "var viewer = new MeshCat.Viewer(" in page
    assert "this.animator=new Animator(this)" in page
    assert re.search(r"display_progress\((\w+)\)\{this\.time=\1", page)
    assert 'add(this,"time"' in page  # the slider edits animator.time
    assert "1/(A.fps||1)" in page or "1 / (json.fps || 1)" in page  # AnimationClip.parse
    anim = None
    for b in re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', page):
        msg = msgpack.unpackb(base64.b64decode(b), strict_map_key=False)
        if isinstance(msg, dict) and msg.get("type") == "set_animation":
            anim = msg
    assert anim is not None
    (clip,) = [a["clip"] for a in anim["animations"] if a["path"] == "/drake/s"]
    assert clip["fps"] == fps
    track = next(tr for tr in clip["tracks"] if tr["name"] == ".position")
    for key, t in zip(track["keys"], times):
        clip_time = key["time"] / clip["fps"]  # what AnimationClip.parse makes of it
        assert clip_time <= t + 1e-9 < clip_time + 1 / fps
        assert key["value"][0] == pytest.approx(t)
