"""Rollout vs station from a stalled box state recorded by diag.py (held actions, the
controller's rollout model vs the seed's world station): does the controller's model see the
wedge?

    python docs/analysis/box_stall/fidelity.py SEED T [controller_field=value ...]
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, GeneralizationRanges
from drake_hand.experiments.trial import _seeded
from drake_hand.experiments.bench import rollout_fidelity, FIDELITY_ACTIONS
from drake_hand.control.rollout import RolloutEngine
from drake_hand.station.world import station_scenario

seed = int(sys.argv[1]); T = float(sys.argv[2])
over = dict(a.split("=") for a in sys.argv[3:])  # controller.<field>=value overrides
d = json.load(open(f"/tmp/box/diag_{seed}.json"))
row = min(d["rows"], key=lambda r: abs(r["t"] - T))
s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
s.estimator.sensing = "proximity"
s = _seeded(s, seed)
for k, v in over.items():
    cur = getattr(s.controller, k)
    setattr(s.controller, k, type(cur)(v) if not isinstance(cur, list) else [float(x) for x in v.split(",")])
station = station_scenario(s, d["world"])
start = (np.asarray(row["q"]), np.asarray(row["motors"]), np.asarray(row["true"]))
print("start t", row["t"], "q", np.round(start[0], 3), "motors", np.round(start[1], 3), "obj", np.round(start[2] * [1e3, 1e3, 57.3], 1))
actions = list(FIDELITY_ACTIONS) + [(k, (0.15, -0.15)) for k in (0, 3, 6)] + [(k, (-0.15, 0.15)) for k in (0, 3, 6)]
engine = RolloutEngine(s, processes=1)
out = rollout_fidelity(station, engine, start, actions)
for f in out:
    print(f"cfg {f['config']} dm {f['dmotor']}: station period {np.round(f['station_period_dxy_mm'], 2)} lookahead {np.round(f['station_lookahead_dxy_mm'], 2)} | "
          f"rollout period {np.round(f['rollout_period_dxy_mm'], 2)} lookahead {np.round(f['rollout_lookahead_dxy_mm'], 2)}", flush=True)
engine.close()
tag = "_".join(f"{k}{v}" for k, v in over.items())
json.dump(out, open(f"/tmp/box/fidelity_{seed}_{T}{tag}.json", "w"))
