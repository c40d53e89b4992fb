"""From a stalled box state recorded by diag.py: the far finger's motor backed off to "just
taut" at the measured joints (motor_angles_for) vs held, all brakes on, 1 s in the seed's
world station: the box's motion and the plate's and the far tip's contact forces after it.

    python docs/analysis/box_stall/backoff.py SEED T
"""
import json, sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, GeneralizationRanges
from drake_hand.experiments.trial import _seeded
from drake_hand.experiments.wiring import held_station
from drake_hand.hand.grasp import motor_angles_for
from drake_hand.station.world import station_scenario

seed = int(sys.argv[1]); T = float(sys.argv[2])
d = json.load(open(f"/tmp/box/diag_{seed}.json"))
row = min(d["rows"], key=lambda r: abs(r["t"] - T))
s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
station = station_scenario(_seeded(s, seed), d["world"])
q, m, obj = np.asarray(row["q"]), np.asarray(row["motors"]), np.asarray(row["true"])
taut = motor_angles_for(s, q)
far = 0 if s.object.initial_xy[0] < 0 else 1
print("motors", np.round(m, 3), "taut at the measured joints", np.round(taut, 3))
for name, motors in (("held", m), ("far backed off", np.where(np.arange(2) == far, taut, m))):
    sim, st = held_station(station, (q, m, obj), motors, np.ones(6), 1.0)
    ctx = sim.station_context()
    pose = np.asarray(st.GetOutputPort("sim.object_pose").Eval(ctx))
    cr = st.GetOutputPort("sim.contact_results").Eval(ctx)
    insp = st.GetOutputPort("sim.query_object").Eval(ctx).inspector()
    forces = {}
    for i in range(cr.num_point_pair_contacts()):
        c = cr.point_pair_contact_info(i); pp = c.point_pair()
        n = insp.GetName(pp.id_A).split("::")[-1] + "/" + insp.GetName(pp.id_B).split("::")[-1]
        if "table" not in n:
            forces[n] = forces.get(n, 0) + np.round(np.linalg.norm(c.contact_force()), 2)
    print(f"{name}: box moved {np.round((pose[:2] - obj[:2]) * 1e3, 2)} mm, yaw {np.rad2deg(pose[2]):.1f} deg (from {np.rad2deg(obj[2]):.1f}); contact forces (N) {forces}", flush=True)
