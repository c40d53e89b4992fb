"""Prints `contact_probe.py`'s log between T0 and T1 s, every K-th update: whether a joint
moved, the true and the estimated object position (mm) and each one's gap to the left and the
right finger (mm; negative: pressed in).

    python docs/results/still_contact/analyze_probe.py SCENARIO OUT.json T0 T1 [K]
"""
import json
import sys

import numpy as np

from drake_hand.estimation.particle_filter import ParticleFilterEstimator
from drake_hand.scenario import load_scenario

scenario = load_scenario(sys.argv[1])
est = ParticleFilterEstimator(scenario)
d = json.load(open(sys.argv[2]))
t, true_xy = np.array(d["t"]), np.array(d["true_xy"])
t0, t1 = float(sys.argv[3]), float(sys.argv[4])
every = int(sys.argv[5]) if len(sys.argv) > 5 else 6
for e in d["log"][::every]:
    at = e["step"] / scenario.estimator.update_rate_hz
    if not t0 <= at <= t1:
        continue
    i = min(int(np.searchsorted(t, at)), len(t) - 1)
    true_gap = est._sensor.finger_clearance(true_xy[i:i + 1, :2],
                                            est._sensor.hand_view(np.array(e["q"])))[0]
    print(f"t={at:5.2f} still={int(e['still'])} true=({true_xy[i, 0] * 1e3:6.1f}, "
          f"{true_xy[i, 1] * 1e3:5.1f}) mean=({e['mean'][0] * 1e3:6.1f}, {e['mean'][1] * 1e3:5.1f}) "
          f"gap left/right: true {true_gap[0] * 1e3:5.1f} / {true_gap[1] * 1e3:5.1f}, "
          f"mean {e['gap'][0] * 1e3:5.1f} / {e['gap'][1] * 1e3:5.1f}")
