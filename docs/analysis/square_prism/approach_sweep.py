"""The approach's joint sweeps against the object (docs/analysis/square_prism/README.md).

    python docs/analysis/square_prism/approach_sweep.py diagrams/square_prism.yaml [X,Y]

For every order of the approach's stages (one joint per finger per stage, each from its start
to the preset grasp's angle), the first overlap deeper than 1 mm between a finger and the object
(at its start pose) before the grasp, and the deepest overlap (signed distances from SceneGraph).
"""
import numpy as np, sys, itertools
from drake_hand.scenario import load_scenario
from drake_hand.hand.plant import make_hand_plant
from drake_hand.hand.grasp import preset_grasp
from pydrake.all import Role
sc = load_scenario(sys.argv[1])
if len(sys.argv) > 2:
    sc.object.initial_xy = [float(v) for v in sys.argv[2].split(",")]
q_grasp = preset_grasp(sc)
plant, sg, h, diagram = make_hand_plant(sc)
ctx = diagram.CreateDefaultContext()
pc = plant.GetMyMutableContextFromRoot(ctx); sgc = sg.GetMyContextFromRoot(ctx)
insp = sg.model_inspector()
def depth(q):
    for j, v in zip(h.joints, q): j.set_angle(pc, float(v))
    qo = sg.get_query_output_port().Eval(sgc)
    worst = 0.0; who = None
    for p in qo.ComputeSignedDistancePairwiseClosestPoints(0.05):
        na, nb = insp.GetName(p.id_A), insp.GetName(p.id_B)
        if ("object_side" in na) != ("object_side" in nb) and "table" not in na+nb:
            if p.distance < worst: worst, who = p.distance, (na if "object" not in na else nb)
    return worst, who
print("grasp", np.round(q_grasp,3), "final depth", np.round(depth(q_grasp)[0]*1e3,1))
for order in itertools.permutations((0,1,2)):
    q = np.zeros(6); worst = (0, None); first=None
    for i in order:
        q0 = q.copy()
        for a in np.linspace(0, 1, 41)[1:]:
            q[[i,3+i]] = q0[[i,3+i]] + a*(q_grasp[[i,3+i]]-q0[[i,3+i]])
            d, who = depth(q)
            if d < -0.001 and first is None and not np.allclose(q, q_grasp): first = (i, round(a,2), who, round(d*1e3,1))
            if d < worst[0]: worst = (d, who)
    print(order, "first >1mm overlap before the grasp:", first, " deepest:", round(worst[0]*1e3,1), worst[1])
