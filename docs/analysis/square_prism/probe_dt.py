"""Rollout time step vs prediction: the same ramp actions from the same state, at the
controller's 40 ms rollout step and at the station's 2 ms; object x displacement (mm)."""
import json, sys, copy
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.trial import _seeded
from drake_hand.control.rollout import RolloutEngine
from drake_hand.hand.grasp import motor_angles_for

name = sys.argv[1]; T = float(sys.argv[2])
s = _seeded(load_scenario(f"diagrams/{name}.yaml"), 1)
rows = json.load(open(f"out/prism/{name}_diag.json"))
row = min(rows, key=lambda r: abs(r["t"] - T))
q = np.asarray(row["q"]); m = motor_angles_for(s, q)
H = s.controller.horizon
step = s.controller.horizon_step
v = s.servo.profile_velocity
dirs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1], [1, 0], [0, 1], [-1, 0], [0, -1]], float)
ramps = m[None, None, :] + dirs[:, None, :] * v * step * np.arange(1, H + 1)[None, :, None]
configs = np.repeat(np.arange(9), len(dirs))
acts = np.tile(ramps, (9, 1, 1))
out = {}
for dt in (0.04, 0.01, 0.002):
    sc = copy.deepcopy(s); sc.controller.rollout_time_step = dt
    eng = RolloutEngine(sc)
    x0 = eng.start_state(q, m, row["true"])
    miss, xy = eng.run(x0, configs, acts)
    dx = (xy[:, -1, 0] - row["true"][0]) * 1e3
    out[dt] = dx
    print(f"dt {dt}: x displacement over {H*step:.1f} s, max {dx.max():.1f} mm, "
          f"best 5: {np.round(np.sort(dx)[-5:], 1)}", flush=True)
print("max |x(40ms) - x(2ms)| per action:", np.round(np.abs(out[0.04] - out[0.002]).max(), 1),
      "median", np.round(np.median(np.abs(out[0.04] - out[0.002])), 1))
