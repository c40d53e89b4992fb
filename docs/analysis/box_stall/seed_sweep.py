"""The approach's overlap with each generalization tuning box at its start (kinematic sweep,
SceneGraph signed distances, stage order distal, middle, proximal as the controller's), with
the preset grasp's pad gaps and whether its far face is beyond the hook's reach.

    python docs/analysis/box_stall/seed_sweep.py 0:100 [cylinders]
"""
import sys
import numpy as np
from drake_hand.scenario import load_scenario
from drake_hand.experiments.generalization import draw_task, GeneralizationRanges
from drake_hand.hand.plant import make_hand_plant
from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import FingertipKinematics, pad_gaps

a, b = (int(v) for v in sys.argv[1].split(":"))
assert b <= 10000
base = load_scenario("diagrams/realistic.yaml")
for seed in range(a, b):
    sc, task = draw_task(base, GeneralizationRanges(), seed)
    if (task["shape"] == "box") == (len(sys.argv) > 2 and sys.argv[2] == "cylinders"):
        continue
    kin = FingertipKinematics.make(sc)
    q = preset_grasp(sc, kin=kin)
    xy = np.asarray(sc.object.initial_xy)
    gaps = pad_gaps(kin.pad_centers(q), xy, 0.0, sc.object.shape)
    box = task["shape"] == "box"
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
    for i in (2, 1, 0):
        q0 = qq.copy()
        for t in np.linspace(0, 1, 41)[1:-1]:
            qq[[i, 3 + i]] = q0[[i, 3 + i]] + t * (q[[i, 3 + i]] - q0[[i, 3 + i]])
            d = depth(qq)
            if d[0] < worst[0]: worst = d
        qq[[i, 3 + i]] = q[[i, 3 + i]]
    half = sc.object.shape.size[0] / 2 if box else sc.object.shape.radius
    print(f"seed {seed:3d} {task['shape']} far side {abs(xy[0]) + half:.4f} m clearance {xy[1] - half:.4f} m gaps {np.round(gaps * 1e3, 1)} mm "
          f"deepest overlap {worst[0] * 1e3:5.1f} mm ({str(worst[1]).split('::')[-1]})", flush=True)
