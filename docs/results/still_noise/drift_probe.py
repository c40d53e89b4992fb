"""Along a trial: per filter update, the mean estimate's x, the motion model's displacement and
the largest joint move since the last update (a JSON of them and the series).

    python docs/results/still_noise/drift_probe.py SCENARIO SEED T OUT.json

Run on tuning seed 9 of diagrams/contact_gate.yaml to 24 s (the drift of 16-24 s):
the displacements sum to 0.0 mm there while the mean moves 25 mm.
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.trial import run_trial
from drake_hand.estimation import particle_filter as pfm
log = []
orig = pfm.ParticleFilterEstimator.predict
def predict(self, s, q6, rng, displacement=None, duration=None, *view):
    out = orig(self, s, q6, rng, displacement, duration, *view)
    log.append((int(s.step), float(s.mean[0]), float(out[1][0]), float(np.max(np.abs(np.asarray(q6) - s.q_prev))) if np.all(np.isfinite(s.q_prev)) else 0.0))
    return out
pfm.ParticleFilterEstimator.predict = predict
s = load_scenario(sys.argv[1]); s.estimator.sensing = "proximity"
r = run_trial(s, progress=False, seed=int(sys.argv[2]), max_time=float(sys.argv[3]))
json.dump({"log": log, "t": r["series"]["t"], "true_xy": r["series"]["true_xy"], "est_xy": r["series"]["est_xy"]}, open(sys.argv[4], "w"))
