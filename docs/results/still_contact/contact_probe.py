"""Along a trial, per filter update: whether a joint moved, the estimate's mean, its gap to each
finger (the footprint's clearance to the finger's pad and links, `finger_clearance`) and the
joints; with the recorded series (ground truth included) for `analyze_probe.py`.

    python docs/results/still_contact/contact_probe.py SCENARIO SEED T OUT.json
"""
import json
import sys

import numpy as np

from drake_hand.estimation import particle_filter as pfm
from drake_hand.experiments.trial import run_trial
from drake_hand.scenario import load_scenario

log = []
orig = pfm.ParticleFilterEstimator.predict


def predict(self, s, q6, rng, displacement=None, duration=None, view=None):
    out = orig(self, s, q6, rng, displacement, duration, view)
    if np.all(np.isfinite(q6)):
        gap = self._sensor.finger_clearance(np.asarray(s.mean[None, :2]),
                                            self._sensor.hand_view(np.asarray(q6, float)))[0]
        log.append(dict(step=int(s.step), mean=[float(a) for a in s.mean[:2]],
                        still=bool(self.hand_still(s, q6)), gap=[float(a) for a in gap],
                        q=[float(a) for a in q6], disp=float(out[1][0])))
    return out


pfm.ParticleFilterEstimator.predict = predict
s = load_scenario(sys.argv[1])
s.estimator.sensing = "proximity"
r = run_trial(s, progress=False, seed=int(sys.argv[2]), max_time=float(sys.argv[3]))
json.dump({"log": log, "t": r["series"]["t"], "true_xy": r["series"]["true_xy"],
           "success": r["success"], "lost_at_s": r["estimate_lost_at_s"]}, open(sys.argv[4], "w"))
print("success", r["success"], "lost at", r["estimate_lost_at_s"], "avg pose error (mm)",
      r["avg_pose_error_mm"])
