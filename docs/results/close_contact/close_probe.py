"""Close-phase probe: approach + close on generalization draws (GEN=0: the BASE scenario itself);
per 0.05 s sample the phase, the commanded and measured motors, the true and estimated object,
the pad gaps at the truth and at the estimate. The optional third argument sets scenario fields
("section.field: value, ..."); since session 28 the scenario's defaults are the slower close
with its 4 N stop, so the estimate-only close is
"{controller.close_contact_tension: 0.0, controller.close_rate: 0.25}". Usage, from the
repository root:

    [BASE=diagrams/realistic.yaml] [GEN=1] python docs/results/close_contact/close_probe.py \
        0:100 OUT.json ["{controller.close_contact_tension: 4.0, controller.close_rate: 0.1}"]
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, load_ranges
from drake_hand.experiments.trial import build_trial_diagram, _seeded
from drake_hand.station.world import sample_world
from drake_hand.station.brakes import StationSimulator
from drake_hand.hand.kinematics import pad_gaps
from drake_hand.control.controller import PHASE_MPPI

import os
base = load_scenario(os.environ.get("BASE", "diagrams/realistic.yaml"))
GEN = os.environ.get("GEN", "1") == "1"
ranges = load_ranges(None)
seeds = [int(x) for x in sys.argv[1].split(",")] if "," in sys.argv[1] else range(*map(int, sys.argv[1].split(":")))
extra = sys.argv[3] if len(sys.argv) > 3 else ""
out = []
for seed in seeds:
    if GEN:
        s, task = draw_task(base, ranges, seed)
    else:
        import copy; s = copy.deepcopy(base); task = dict(shape="default", start_xy=s.object.initial_xy, goal_xy=s.object.goal_xy)
    if extra:
        import yaml
        for k, v in yaml.safe_load(extra).items():
            sec, f = k.split(".")
            setattr(getattr(s, sec), f, v)
    s.estimator.sensing = "proximity"
    s = _seeded(s, seed)
    world = sample_world(s.world, seed)
    parts = build_trial_diagram(s, world=world)
    sim = StationSimulator(parts.diagram, s)
    d = parts.diagram
    root = sim.context
    P = lambda n: np.array(d.GetOutputPort(n).Eval(root))
    kin = parts.controller._kin
    sim.initialize()
    rows = []
    t = 0.0
    t_mppi = None
    while True:
        diag = d.GetOutputPort("controller.diagnostics").Eval(root)
        truth, est = P("sim.object_pose"), P("estimator.object_pose_estimated")
        q = P("hand.joint_position_measured")
        m = P("hand.motor_position_measured")
        cmd = P("controller.motor_position_command")
        pc = kin.pad_centers(q)
        rows.append(dict(t=t, phase=int(diag.phase), cmd=cmd.tolist(), m=m.tolist(), q=q.tolist(),
                         truth=truth.tolist(), est=est.tolist(),
                         gap_true=pad_gaps(pc, truth[:2], truth[2], s.object.shape).tolist(),
                         gap_est=pad_gaps(pc, est[:2], est[2], s.object.shape).tolist()))
        if diag.phase == PHASE_MPPI and t_mppi is None:
            t_mppi = t
        if t_mppi is not None and t >= t_mppi + 0.3:
            break
        if t > 30:
            break
        t = round(t + 0.05, 9)
        sim.advance_to(t)
    parts.controller.close()
    print(seed, task["shape"], "t_mppi", t_mppi, "moved", np.round((np.array(rows[-1]["truth"][:2]) - rows[0]["truth"][:2]) * 1e3, 1), "cone", round(world.get("tof_cone_half_angle_deg", 0), 1), "stops", int(diag.close_load_stops), flush=True)
    out.append(dict(seed=seed, task=task, world=world, rows=rows, close_load_stops=int(diag.close_load_stops)))
json.dump(out, open(sys.argv[2], "w"))
