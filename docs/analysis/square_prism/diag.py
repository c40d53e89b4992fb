"""Diagnose square_prism (tuning seed 1): truth vs estimate incl. yaw, MPPI's costs and
predicted displacement, the stall count, during the first seconds of MPPI."""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.trial import build_trial_diagram, _seeded
from drake_hand.station.brakes import StationSimulator

name = sys.argv[1] if len(sys.argv) > 1 else "square_prism"
T = float(sys.argv[2]) if len(sys.argv) > 2 else 16.0
s = _seeded(load_scenario(f"diagrams/{name}.yaml"), 1)
parts = build_trial_diagram(s)
sim = StationSimulator(parts.diagram, s)
sim.initialize()
root = sim.context
P = lambda n: parts.diagram.GetOutputPort(n)
ctl = parts.controller
ctl_ctx = ctl.GetMyContextFromRoot(root)
rows = []
t = 0.0
while t <= T:
    truth = np.asarray(P("sim.object_pose").Eval(root))
    est = np.asarray(P("estimator.object_pose_estimated").Eval(root))
    d = P("controller.diagnostics").Eval(root)
    st = ctl_ctx.get_abstract_state(0).get_value()
    rows.append({"t": t, "true": truth.tolist(), "est": est.tolist(), "config": d.config,
                 "costs": list(d.config_costs), "stalled": d.stalled,
                 "pred_dxy": np.asarray(st.predicted_dxy).tolist(), "phase": d.phase,
                 "q": np.asarray(P("hand.joint_position_measured").Eval(root)).tolist()})
    if int(round(t * 10)) % 5 == 0:
        print(f"{t:5.1f} ph{d.phase} true ({truth[0]*1e3:6.1f},{truth[1]*1e3:5.1f},{np.rad2deg(truth[2]):6.1f}deg) "
              f"est ({est[0]*1e3:6.1f},{est[1]*1e3:5.1f},{np.rad2deg(est[2]):6.1f}deg) cfg {d.config} "
              f"stalled {d.stalled} pred {np.asarray(st.predicted_dxy)*1e3} "
              f"costs {np.round(d.config_costs, 2)}", flush=True)
    t = round(t + 0.1, 9)
    sim.advance_to(t)
json.dump(rows, open(f"out/prism/{name}_diag.json", "w"))
