"""Does the controller's rollout model see a small box squeezed out of the pinch? A
generalization tuning seed's box redrawn at 35-45 mm (docs/results/reachable_boxes/), its
closed loop with the ground truth as the estimate (fiducial) advanced to T s (before MPPI's
first push), then held actions from that true state: the station's object displacement (x, y)
against the rollout model's, over one control period and over the lookahead
(`drake_hand.experiments.bench.rollout_fidelity`). Run from the repository root:

    python docs/analysis/generalization/small_box_fidelity.py SEED T > out.txt
"""
import sys

import numpy as np

from drake_hand.control.rollout import RolloutEngine
from drake_hand.experiments.bench import FIDELITY_ACTIONS, rollout_fidelity
from drake_hand.experiments.generalization import draw_task, load_ranges
from drake_hand.experiments.trial import _seeded, build_trial_diagram
from drake_hand.hand.plant import JOINT_NAMES
from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.world import sample_world, station_scenario

seed, T = int(sys.argv[1]), float(sys.argv[2])
assert seed < 10000, "tuning seeds only"
s, task = draw_task(load_scenario("diagrams/realistic.yaml"),
                    load_ranges("docs/results/reachable_boxes/small_boxes.yaml"), seed)
s.estimator.sensing = "fiducial"
s = _seeded(s, seed)
world = sample_world(s.world, seed)
parts = build_trial_diagram(s, world=world)
sim = StationSimulator(parts.diagram, s)
sim.initialize()
sim.advance_to(T)
root = sim.context
pc = sim.plant_context()
q = np.array([sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])
motors = np.asarray(parts.diagram.GetOutputPort("hand.motor_position_measured").Eval(root))
obj = np.asarray(parts.diagram.GetOutputPort("sim.object_pose").Eval(root))
parts.controller.close()
print("task", task)
print(f"t {T}: q {np.round(q, 3)} motors {np.round(motors, 3)} object "
      f"({obj[0]*1e3:.1f}, {obj[1]*1e3:.1f}) mm, {np.rad2deg(obj[2]):.1f} deg")
# the benchmark's held actions, and configuration 6 (left distal, right proximal free: MPPI's
# first choice in the closed loop) with the left motor unwound as far as its plans went
actions = list(FIDELITY_ACTIONS) + [(6, d) for d in ((-0.1, 0.0), (-0.2, 0.0), (-0.3, 0.0),
                                                   (-0.5, 0.0), (-0.3, 0.2), (-0.3, -0.2))]
engine = RolloutEngine(s, processes=1)
for f in rollout_fidelity(station_scenario(s, world), engine, (q, motors, obj), actions):
    sp, rp = np.round(f["station_period_dxy_mm"], 1), np.round(f["rollout_period_dxy_mm"], 1)
    sl, rl = np.round(f["station_lookahead_dxy_mm"], 1), np.round(f["rollout_lookahead_dxy_mm"], 1)
    print(f"config {f['config']} dmotor {f['dmotor']}: period station {sp} rollout {rp} | "
          f"lookahead station {sl} rollout {rl} (mm)", flush=True)
engine.close()
