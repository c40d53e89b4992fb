"""Tuning seed 9 of the default scenario with the contact gate (diagrams/contact_gate.yaml):
how many particles the gate holds, and the mean estimate's gap to the fingers, every 15th
update up to T s (the drift is at 13-24 s).

    python docs/results/contact_gate/gate_probe.py T
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.trial import run_trial
from drake_hand.estimation import particle_filter as pfm

log = []
orig = pfm.ParticleFilterEstimator.untouched
def untouched(self, s, q6):
    held = orig(self, s, q6)
    view = self._sensor.hand_view(q6)
    gm = float(self._sensor.clearance(np.asarray(s.mean)[None, :2], view)[0])
    log.append((int(s.step), float(s.mean[0]), gm, int(held.sum())))
    return held
pfm.ParticleFilterEstimator.untouched = untouched
s = load_scenario("diagrams/contact_gate.yaml")
s.estimator.sensing = "proximity"
r = run_trial(s, progress=False, seed=9, max_time=float(sys.argv[1]))
t = np.asarray(r["series"]["t"]); tx = np.asarray(r["series"]["true_xy"])
json.dump(log, open("/tmp/gate_probe.json", "w"))
for k in range(0, len(log), 15):
    st, mx, gm, nh = log[k]
    print(f"update {st}: mean x {mx*1e3:.1f} mm, mean's gap to the fingers {gm*1e3:.1f} mm, held {nh}")
