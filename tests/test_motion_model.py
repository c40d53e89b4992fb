"""The filter's motion model against the station (drake_hand/estimation/motion_model.py).

The station pushes the object with a held command; the motion model replays the measured
joints of each 30 Hz period from the object's true pose at its start, and the replayed
displacements are summed and compared with the station's. Measured while writing this (0.5 s
pushes from the x = 0 mid-task grasp): the projection of the replayed path on the station's was
0.31 / 0.60 / 0.55 with the finger PD at [20, 0.5], 0.61 / 0.85 / 0.86 at [600, 15] (a push by
the left proximal joint that moves the object 17 mm, a middle-joint squeeze, a roll).
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.control.rollout import BRAKE_CONFIGS
from drake_hand.estimation.motion_model import ObjectMotionModel
from drake_hand.experiments.wiring import held_station, mid_task_state
from drake_hand.scenario import load_scenario

# (brake configuration, motor offsets in rad from the grasp's): the middle joints squeeze,
# the distal joints roll (both move the object 3-5 mm in 0.5 s).
PUSHES = ((4, (0.1, 0.0)), (8, (-0.05, 0.1)))


def _replayed_share(gains, config, dmotor, duration=0.4) -> tuple[float, float]:
    """(station displacement in mm, the replay's summed displacement projected on it as a
    share of it)."""
    s = load_scenario()
    s.estimator.motion_finger_gains = list(gains)
    start = mid_task_state(s)
    sim, st = held_station(s, start, np.asarray(start[1]) + dmotor, BRAKE_CONFIGS[config], 0.0)
    q_port = st.GetOutputPort("hand.joint_position_measured")
    pose_port = st.GetOutputPort("sim.object_pose")
    period = 1.0 / s.estimator.update_rate_hz
    qs = [np.array(q_port.Eval(sim.station_context()))]
    poses = [np.array(pose_port.Eval(sim.station_context()))]
    for i in range(1, int(round(duration / period)) + 1):
        sim.advance_to(i * period)
        qs.append(np.array(q_port.Eval(sim.station_context())))
        poses.append(np.array(pose_port.Eval(sim.station_context())))
    model = ObjectMotionModel(s)
    replayed = sum(model.displacement(qs[i - 1], qs[i], poses[i - 1], period)[:2]
                   for i in range(1, len(qs)))
    moved = poses[-1][:2] - poses[0][:2]
    return float(np.linalg.norm(moved) * 1e3), float(replayed @ moved / (moved @ moved))


STIFF = (600.0, 15.0)  # docs/results/motion_finger_gains/


@pytest.mark.parametrize("config, dmotor", PUSHES)
def test_stiff_finger_gains_replay_the_push(config, dmotor):
    """Fingers that follow the measured path closely: the replay follows most of the push."""
    moved_mm, share = _replayed_share(STIFF, config, dmotor)
    assert moved_mm > 2.0  # the station did push
    assert share > 0.75, share


def test_default_finger_gains_fall_behind_the_push():
    """The default gains [20, 0.5]: a pushing finger lags the measured path, so the replay
    moves the object much less than the station did (docs/realistic_world.md, "The motion
    model's fingers"; the default stays, see docs/results/motion_finger_gains/plan.md)."""
    gains = load_scenario().estimator.motion_finger_gains
    _, share = _replayed_share(gains, *PUSHES[0])
    assert share < 0.7, (gains, share)
