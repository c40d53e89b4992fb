"""Is there any path of the far finger from the open hand to the preset grasp that passes no
deeper into the box than the grasp itself? A bottleneck (minimax overlap) search over a grid
of the far finger's three joint angles (the near finger open), 26-connected moves (joints moving
together), SceneGraph signed distances between the object and the finger links
(`drake_hand.hand.grasp.finger_overlap`).

    python docs/analysis/box_stall/path_search.py SEED [GRID_STEP_RAD=0.08]
"""
import heapq
import itertools
import sys

import numpy as np

from drake_hand.experiments.generalization import GeneralizationRanges, draw_task
from drake_hand.hand.grasp import finger_overlap, preset_grasp
from drake_hand.hand.hand_sdf import JOINT_UPPER_LIMIT
from drake_hand.scenario import load_scenario

seed = int(sys.argv[1])
assert seed < 10000, "tuning seeds only"
step = float(sys.argv[2]) if len(sys.argv) > 2 else 0.08
sc, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
q_grasp = preset_grasp(sc)
far = 0 if sc.object.initial_xy[0] < 0 else 1  # the finger on the object's side pushes it across
overlap = finger_overlap(sc)


def depth(q_far) -> float:
    q = np.zeros(6)
    q[3 * far:3 * far + 3] = q_far
    return overlap(q)


target = q_grasp[3 * far:3 * far + 3]
axes = [np.unique(np.r_[np.arange(0, JOINT_UPPER_LIMIT, step), target[j], JOINT_UPPER_LIMIT])
        for j in range(3)]
goal = tuple(int(np.argmin(np.abs(axes[j] - target[j]))) for j in range(3))
shape = tuple(len(a) for a in axes)
D = np.zeros(shape)
for idx in np.ndindex(shape):
    D[idx] = depth([axes[j][idx[j]] for j in range(3)])
moves = [m for m in itertools.product((-1, 0, 1), repeat=3) if any(m)]
best, queue = {}, [(D[0, 0, 0], (0, 0, 0))]
while queue:
    b, node = heapq.heappop(queue)
    if node in best:
        continue
    best[node] = b
    if node == goal:
        break
    for m in moves:
        n = tuple(np.add(node, m))
        if all(0 <= n[j] < shape[j] for j in range(3)) and n not in best:
            heapq.heappush(queue, (max(b, D[n]) if n != goal else b, n))
print(f"seed {seed} ({task['shape']}), far finger {'left' if far == 0 else 'right'}, grasp "
      f"{np.round(target, 2)} rad: {D[goal] * 1e3:.1f} mm deep at the grasp; the shallowest path "
      f"passes {best[goal] * 1e3:.1f} mm deep (grid {shape})")
