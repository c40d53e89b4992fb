"""Box stall diagnosis on a generalization tuning seed: the station's box pose and yaw, its
contacts (which bodies/geometries, normal force), its signed distance to the palm plate, and
the controller's phase/config, sampled through the closed loop.

    python docs/analysis/box_stall/diag.py SEED T [key=value world overrides, e.g. table_friction=0.25]
"""
import sys, json
import numpy as np
from drake_hand.station.station import station_plant
from tuning_trial import start_closed_loop

seed = int(sys.argv[1]); T = float(sys.argv[2])
over = dict(a.split("=") for a in sys.argv[3:])
task, world, parts, sim = start_closed_loop(seed, world_overrides={k: float(v) for k, v in over.items()})
print("task", task, "world", {k: world[k] for k in ("table_friction", "pad_friction", "object_mass", "object_scale")})
root = sim.context
P = lambda n: parts.diagram.GetOutputPort(n)
plant = station_plant(parts.station)
pc = plant.GetMyContextFromRoot(root)
sg = parts.station.GetSubsystemByName([n for n in ("scene_graph",) if parts.station.HasSubsystemNamed(n)][0]) if parts.station.HasSubsystemNamed("scene_graph") else None
def gname(gid):
    insp = P("sim.query_object").Eval(root).inspector()
    return insp.GetName(gid)
rows = []
t = 0.0
while t <= T + 1e-9:
    truth = np.asarray(P("sim.object_pose").Eval(root))
    est = np.asarray(P("estimator.object_pose_estimated").Eval(root))
    d = P("controller.diagnostics").Eval(root)
    cr = P("sim.contact_results").Eval(root)
    qo = P("sim.query_object").Eval(root)
    insp = qo.inspector()
    contacts = []
    for i in range(cr.num_point_pair_contacts()):
        c = cr.point_pair_contact_info(i)
        pp = c.point_pair()
        na, nb = insp.GetName(pp.id_A), insp.GetName(pp.id_B)
        f = np.asarray(c.contact_force())
        contacts.append((na.split("::")[-1], nb.split("::")[-1], np.round(np.asarray(c.contact_point()) * 1e3, 1).tolist(),
                         np.round(f, 2).tolist(), round(pp.depth * 1e3, 2)))
    for i in range(cr.num_hydroelastic_contacts()):
        c = cr.hydroelastic_contact_info(i)
        contacts.append(("hydro", np.round(np.asarray(c.contact_surface().centroid()) * 1e3, 1).tolist(), np.round(np.asarray(c.F_Ac_W().translational()), 2).tolist()))
    # signed distance object-palm
    sd = None
    for p in qo.ComputeSignedDistancePairwiseClosestPoints(0.05):
        na, nb = insp.GetName(p.id_A), insp.GetName(p.id_B)
        if ("palm" in na or "palm" in nb) and ("object" in na or "object" in nb):
            sd = p.distance if sd is None else min(sd, p.distance)
    q = np.asarray(P("hand.joint_position_measured").Eval(root))
    mot = np.asarray(P("hand.motor_position_measured").Eval(root))
    rows.append({"motors": mot.tolist(), "t": t, "true": truth.tolist(), "est": est.tolist(), "phase": d.phase, "config": d.config,
                 "sd_palm_mm": None if sd is None else sd * 1e3, "contacts": contacts, "q": q.tolist()})
    dense = 2.5 <= t <= 6.0
    if dense or int(round(t * 10)) % 10 == 0:
        print(f"{t:5.1f} ph{d.phase} cfg{d.config:2d} true ({truth[0]*1e3:6.1f},{truth[1]*1e3:5.1f},{np.rad2deg(truth[2]):6.1f}deg) "
              f"est ({est[0]*1e3:6.1f},{est[1]*1e3:5.1f},{np.rad2deg(est[2]):6.1f}deg) sd_palm {None if sd is None else round(sd*1e3,2)} mm q {np.round(q,2)}", flush=True)
        for c in contacts:
            if "table" in str(c[:2]) and not dense:
                pass
            print("      ", c)
    t = round(t + 0.1, 9)
    sim.advance_to(t)
parts.controller.close()
tag = "_".join(f"{k}{v}" for k, v in over.items())
json.dump({"world": world, "rows": rows}, open(f"/tmp/box/diag_{seed}{tag}.json", "w"))
