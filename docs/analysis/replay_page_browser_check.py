"""Checks a trial's replay page in a real (headless) browser: seeks Meshcat's animation to a few
times the way its time slider does, and reads the live box and the blue estimate's position in
the three.js scene, next to the trial's recorded series.

    .venv/bin/drake-hand trial --duration 12 --html out/r.html --json out/r.json
    .venv/bin/python docs/analysis/replay_page_browser_check.py out/r.html out/r.json

Needs `chromium` on the PATH and tornado (installed with dask's distributed) for the DevTools
websocket. Prints JSON: per time, the box's text, the sample it used, the box's pose error
against |est_xy - true_xy| of that sample, and the scene estimate's distance (mm) from the
sample's est_xy; then the clock while playing. Not a test: the suite runs no browser.
"""

from __future__ import annotations

import argparse
import base64
import itertools
import json
import re
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np
from tornado.ioloop import IOLoop
from tornado.websocket import websocket_connect

SEEK = """(async () => {
  const a = viewer.animator; a.pause(); a.time = %(t)s; a.seek(%(t)s);
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  const o = viewer.scene_tree.find(["drake", "estimator", "object"]).object;
  o.updateWorldMatrix(true, false);
  const p = new MeshCat.THREE.Vector3().setFromMatrixPosition(o.matrixWorld);
  return {box: document.getElementById("drake-hand-live").textContent, xyz: [p.x, p.y, p.z]};
})()"""
PLAYING = """(async () => {
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return {time: viewer.animator.time, playing: viewer.animator.playing,
          box: document.getElementById("drake-hand-live").textContent.split("\\n")[0]};
})()"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("page", type=Path)
    ap.add_argument("result", type=Path)
    ap.add_argument("--times", default="0,2,5,7,9.3")
    ap.add_argument("--port", type=int, default=9337)
    ap.add_argument("--screenshot", type=Path)
    args = ap.parse_args()
    series = json.loads(args.result.read_text())["series"]
    times = [float(x) for x in args.times.split(",")]
    profile = tempfile.mkdtemp(prefix="replay_check_")
    proc = subprocess.Popen(
        ["chromium", "--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
         "--use-angle=swiftshader", f"--remote-debugging-port={args.port}",
         "--window-size=1200,800", f"--user-data-dir={profile}",
         f"file://{args.page.resolve()}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        IOLoop.current().run_sync(lambda: _check(args, series, times), timeout=180)
    finally:
        proc.terminate()
        proc.wait(10)


async def _check(args, series, times):
    ws_url = None
    for _ in range(150):
        try:
            pages = json.load(urllib.request.urlopen(f"http://127.0.0.1:{args.port}/json/list"))
            pages = [p for p in pages if p["type"] == "page"]
            if pages:
                ws_url = pages[0]["webSocketDebuggerUrl"]
                break
        except OSError:
            pass
        time.sleep(0.2)
    ws = await websocket_connect(ws_url, max_message_size=50_000_000)
    ids = itertools.count(1)

    async def call(method, **params):
        i = next(ids)
        ws.write_message(json.dumps({"id": i, "method": method, "params": params}))
        while True:
            msg = json.loads(await ws.read_message())
            if msg.get("id") == i:
                return msg

    async def evaluate(expr):
        r = await call("Runtime.evaluate", expression=expr, awaitPromise=True,
                       returnByValue=True)
        return r["result"].get("result", {}).get("value", r)

    loaded = False
    for _ in range(300):
        loaded = await evaluate(
            "!!(window.viewer && viewer.animator && viewer.animator.actions.length)")
        if loaded is True:
            break
        time.sleep(0.1)
    out = {"loaded": loaded, "duration_s": await evaluate("viewer.animator.duration"),
           "rows": []}
    t_s = np.asarray(series["t"])
    for tau in times:
        v = await evaluate(SEEK % {"t": tau})
        k = int(np.argmin(np.abs(t_s - tau)))
        est, true = np.asarray(series["est_xy"][k]), np.asarray(series["true_xy"][k])
        scene_xy = np.array([v["xyz"][0], -v["xyz"][2]])  # three.js is y-up: (x, z, -y)
        m = re.search(r"pose error: ([\d.]+) mm", v["box"])
        out["rows"].append({
            "animation_time_s": tau, "box": v["box"].split("\n"),
            "series_sample_s": float(t_s[k]),
            "box_pose_error_mm": float(m.group(1)) if m else None,
            "series_pose_error_mm": round(float(np.linalg.norm(est - true) * 1e3), 2),
            "scene_estimate_minus_series_mm": round(float(np.linalg.norm(scene_xy - est) * 1e3),
                                                    3)})
    await evaluate("viewer.animator.reset(); viewer.animator.play(); 0")
    time.sleep(1.5)
    out["playing"] = await evaluate(PLAYING)
    if args.screenshot:
        shot = await call("Page.captureScreenshot", format="png")
        args.screenshot.write_bytes(base64.b64decode(shot["result"]["data"]))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
