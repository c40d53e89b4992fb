"""A wedged box and its estimate through the closed loop, on a generalization tuning seed: the
station's box (x, y in mm, yaw in deg, W frame), its roll and pitch (deg) and height (mm), and
the estimate's (x, y, yaw), every second.

    python docs/analysis/box_stall/estimate_probe.py SEED T
"""
import sys

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hand.station.station import station_plant
from tuning_trial import start_closed_loop

seed, T = int(sys.argv[1]), float(sys.argv[2])
task, _, parts, sim = start_closed_loop(seed)
root = sim.context
port = parts.diagram.GetOutputPort
plant = station_plant(parts.station)
plant_context = plant.GetMyContextFromRoot(root)
box = plant.get_body(next(iter(plant.GetFloatingBaseBodies())))
print("task", task)
t = 0.0
while t <= T + 1e-9:
    X = plant.EvalBodyPoseInWorld(plant_context, box)
    rpy = RollPitchYaw(X.rotation())
    true = np.asarray(port("sim.object_pose").Eval(root))
    est = np.asarray(port("estimator.object_pose_estimated").Eval(root))
    print(f"{t:5.1f} s  true ({true[0] * 1e3:6.1f}, {true[1] * 1e3:5.1f}, {np.rad2deg(true[2]):5.1f})"
          f"  estimate ({est[0] * 1e3:6.1f}, {est[1] * 1e3:5.1f}, {np.rad2deg(est[2]):5.1f})"
          f"  roll {np.rad2deg(rpy.roll_angle()):5.2f}  pitch {np.rad2deg(rpy.pitch_angle()):5.2f}"
          f"  z {X.translation()[2] * 1e3:5.1f}", flush=True)
    t = round(t + 1.0, 9)
    sim.advance_to(t)
parts.controller.close()
