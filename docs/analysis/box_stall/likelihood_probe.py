"""What the readings say about a wedged box, on a generalization tuning seed: the closed loop
runs to T s, then 60 readings (2 s at 30 Hz, the box and the hand still) are scored with the
filter's own beam likelihood over a grid of poses about the station's true box, the true x kept,
y offset -4..14 mm (rows; + is away from the palm plate) and yaw offset -4..16 deg (columns).
Prints the summed log-likelihood (0 at the best cell; P marks a pose the penetration check
rejects) and the true and estimated (x, y, yaw) averaged over those 2 s.

    python docs/analysis/box_stall/likelihood_probe.py SEED T [none|sweep|oracle]

The third argument is `estimator.calibration` (default: the scenario's, none).
"""
import sys

import numpy as np

from drake_hand.estimation.pf_core import beam_log_likelihood, validate_readings
from tuning_trial import start_closed_loop

seed, T = int(sys.argv[1]), float(sys.argv[2])
_, _, parts, sim = start_closed_loop(seed, calibration=sys.argv[3] if len(sys.argv) > 3 else None)
root = sim.context
station = parts.station
station_context = station.GetMyContextFromRoot(root)
port = parts.diagram.GetOutputPort
sim.advance_to(T)
cfg, sensor = parts.estimator._cfg, parts.estimator._sensor
readings, joints, true, est = [], [], [], []
t = T
for _ in range(60):
    t += 1 / 30
    sim.advance_to(t)
    readings.append(np.array(station.GetOutputPort("hand.tof_range_measured").Eval(station_context)))
    joints.append(np.array(station.GetOutputPort("hand.joint_position_measured").Eval(station_context)))
    true.append(np.array(port("sim.object_pose").Eval(root)))
    est.append(np.array(port("estimator.object_pose_estimated").Eval(root)))
parts.controller.close()
true, est = np.mean(true, 0), np.mean(est, 0)
print(f"true ({true[0] * 1e3:.1f}, {true[1] * 1e3:.1f}) mm {np.rad2deg(true[2]):.1f} deg; "
      f"estimate ({est[0] * 1e3:.1f}, {est[1] * 1e3:.1f}) mm {np.rad2deg(est[2]):.1f} deg")
dys, dyaws = np.arange(-4, 14.1, 2.0), np.arange(-4, 16.1, 2.0)
grid = np.array([[true[0], true[1] + dy * 1e-3, true[2] + np.deg2rad(da)]
                 for dy in dys for da in dyaws])
log_l, penetrating = np.zeros(len(grid)), np.zeros(len(grid), bool)
for z_raw, q6 in zip(readings, joints):
    z, valid, _ = validate_readings(z_raw.reshape(-1).astype(float), cfg.z_max_mm)
    view = sensor.hand_view(q6)
    log_l += beam_log_likelihood(z, sensor.expected_readings(grid, view), cfg.sigma_mm, cfg.w1,
                                 cfg.w2, cfg.z_max_mm, valid_mask=valid)
    penetrating |= sensor.penetrating(grid, view)
log_l -= log_l.max()
print("dy (mm) \\ dyaw (deg) " + " ".join(f"{d:6.0f}" for d in dyaws))
for i, dy in enumerate(dys):
    cells = slice(i * len(dyaws), (i + 1) * len(dyaws))
    print(f"{dy:20.0f} " + " ".join(f"{v:5.0f}{'P' if p else ' '}"
                                     for v, p in zip(log_l[cells], penetrating[cells])))
