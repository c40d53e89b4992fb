"""The deepest overlap of a finger link with the object while the approach moves the fingers to
a grasp, stage by stage (one joint of each finger per stage, distal, middle, proximal as the
controller's), from SceneGraph signed distances; the palm and the table are left out. Shared by
`seed_sweep.py` and `reach_sweep.py` (run from the repository root)."""
import numpy as np
from drake_hand.hand.plant import make_hand_plant


def deepest_approach_overlap(sc, q_grasp, order=(2, 1, 0), steps=41):
    """(signed distance in m, < 0 for an overlap, and the finger geometry's name) of the
    deepest finger-object overlap strictly between the approach's start (zero joints) and the
    grasp `q_grasp` (6,)."""
    plant, sg, h, diagram = make_hand_plant(sc)
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx); sgc = sg.GetMyContextFromRoot(ctx)
    insp = sg.model_inspector()

    def depth(qq):
        for j, v in zip(h.joints, qq): j.set_angle(pc, float(v))
        worst, who = 0.0, None
        for p in sg.get_query_output_port().Eval(sgc).ComputeSignedDistancePairwiseClosestPoints(0.05):
            na, nb = insp.GetName(p.id_A), insp.GetName(p.id_B)
            if ("object_side" in na) != ("object_side" in nb) and "table" not in na + nb and "palm" not in na + nb:
                if p.distance < worst: worst, who = p.distance, (na if "object" not in na else nb)
        return worst, who

    qq = np.zeros(6); worst = (0.0, None)
    for i in order:
        q0 = qq.copy()
        for t in np.linspace(0, 1, steps)[1:-1]:
            qq[[i, 3 + i]] = q0[[i, 3 + i]] + t * (q_grasp[[i, 3 + i]] - q0[[i, 3 + i]])
            d = depth(qq)
            if d[0] < worst[0]: worst = d
        qq[[i, 3 + i]] = q_grasp[[i, 3 + i]]
    return worst
