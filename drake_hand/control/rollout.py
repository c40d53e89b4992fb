"""The MPPI rollout model: its own Drake Diagram (plant + scene graph, no visualizers), built from
the same model files as the station by `add_hand_plant`, with a coarser time step.

A rollout starts from the *estimated* state (measured joint angles, measured motor angles, the
estimated object (x, y, theta), upright and at rest, zero velocities), holds one brake
configuration over the whole horizon (the braked joints are Locked in that configuration's own
context), and applies one motor command per horizon step (`substeps` plant steps each).

Rollouts run in C++ through `BatchEvalUniquePeriodicDiscreteUpdate`, one call per
(configuration, horizon step) over all of that configuration's samples, on
`controller.workers` threads (the GIL is released). Measured here: about 120 us per plant step
on one core and 67 us on two, identical results to stepping one context. Fingertip contact is
read from the batch states with vectorized planar kinematics (pad centres vs the object's
outline), so no contact results or geometry queries are evaluated per rollout.
"""

from __future__ import annotations

import numpy as np
from pydrake.common import Parallelism
from pydrake.systems.analysis import BatchEvalUniquePeriodicDiscreteUpdate
from pydrake.systems.framework import DiagramBuilder

from drake_hand.hand.kinematics import (
    PlanarHandKinematics,
    pad_gaps,
    yaw_from_quaternion,
)
from drake_hand.hand.plant import add_hand_plant, object_pose
from drake_hand.scenario import Scenario

NUM_CONFIGS = 9


def brake_configuration(k: int) -> np.ndarray:
    """Brakes (6, 1 = engaged) of configuration k in 0..8: joint k // 3 of the left finger and
    joint k % 3 of the right finger are free, every other joint is braked."""
    b = np.ones(6)
    b[k // 3] = 0.0
    b[3 + k % 3] = 0.0
    return b


BRAKE_CONFIGS = np.array([brake_configuration(k) for k in range(NUM_CONFIGS)])


class RolloutEngine:
    """Runs batches of rollouts of the rollout Diagram (see the module docstring)."""

    def __init__(self, scenario: Scenario, workers: int | None = None,
                 contact_tolerance: float = 0.001):
        c = scenario.controller
        self.scenario = scenario
        self.time_step = float(c.rollout_time_step)
        self.substeps = max(1, int(round(c.horizon_step / self.time_step)))
        self.workers = int(c.workers if workers is None else workers)
        self._parallel = Parallelism(self.workers)
        self.contact_tolerance = contact_tolerance
        self.object_base = c.rollout_object_base
        builder = DiagramBuilder()
        plant, _, h = add_hand_plant(builder, scenario, time_step=self.time_step,
                                     object_base=self.object_base,
                                     planar_damping=c.rollout_planar_damping)
        self._port = builder.ExportInput(plant.get_desired_state_input_port(h.hand), "desired")
        self.diagram = builder.Build()
        self.plant, self.handles = plant, h
        self.lo, self.hi = scenario.servo.position_limits
        self.nq = plant.num_positions()
        self._planar = (plant.GetJointByName("object_planar")
                        if self.object_base == "planar" else None)
        self._obj_q = (self._planar.position_start() if self._planar is not None
                       else h.object_body.floating_positions_start())
        self._contexts = []
        for k in range(NUM_CONFIGS):
            ctx = self.diagram.CreateDefaultContext()
            pc = plant.GetMyMutableContextFromRoot(ctx)
            for joint, on in zip(h.joints, BRAKE_CONFIGS[k]):
                if on:
                    joint.Lock(pc)
            self.diagram.get_input_port(0).FixValue(ctx, np.zeros(4))
            self._contexts.append(ctx)
        self._scratch = self.diagram.CreateDefaultContext()
        self.kinematics = PlanarHandKinematics(scenario)

    # ------------------------------------------------------------------ state
    def start_state(self, q6, motors, obj_xytheta) -> np.ndarray:
        """The rollout Diagram's state vector for an estimated state (zero velocities)."""
        p, h = self.plant, self.handles
        pc = p.GetMyMutableContextFromRoot(self._scratch)
        p.SetPositions(pc, np.zeros(self.nq))
        p.SetVelocities(pc, np.zeros(p.num_velocities()))
        for j, v in zip(h.joints, q6):
            j.set_angle(pc, float(np.clip(v, 0.0, np.pi / 2)))
        for j, v in zip(h.motors, motors):
            j.set_angle(pc, float(v))
        x, y, th = (list(obj_xytheta) + [0.0])[:3]
        if self._planar is not None:
            self._planar.set_pose(pc, [x, y], th)
        else:
            p.SetFreeBodyPose(pc, h.object_body, object_pose(self.scenario, (x, y), th))
        return p.GetPositionsAndVelocities(pc).copy()

    def object_pose_from_states(self, X) -> tuple[np.ndarray, np.ndarray]:
        """X (nx, n) -> (xy (n, 2), yaw (n,)) of the object."""
        if self._planar is not None:
            q = X[self._obj_q: self._obj_q + 3]
            return q[:2].T.copy(), q[2].copy()
        q = X[self._obj_q: self._obj_q + 7]
        return q[4:6].T.copy(), yaw_from_quaternion(*q[:4])

    def tips_not_in_contact(self, X) -> np.ndarray:
        """X (nx, n) -> (n,) number of fingertips not touching the object (0..2)."""
        q6 = X[self.handles.joint_q_index].T
        xy, yaw = self.object_pose_from_states(X)
        gaps = pad_gaps(self.kinematics.pad_centers(q6), xy, yaw,
                              self.scenario.object.shape)
        return np.sum(gaps > self.contact_tolerance, axis=-1)

    # ------------------------------------------------------------------ rollouts
    def run(self, x0, config_idx, actions):
        """config_idx (n,), actions (n, T, 2) -> (not_in_contact (n, T), object_xy (n, T, 2))."""
        config_idx = np.asarray(config_idx, int)
        actions = np.clip(np.asarray(actions, float), self.lo, self.hi)
        n, T = actions.shape[:2]
        miss = np.zeros((n, T))
        xy = np.zeros((n, T, 2))
        for k in np.unique(config_idx):
            ix = np.flatnonzero(config_idx == k)
            X = np.asfortranarray(np.repeat(np.asarray(x0, float)[:, None], len(ix), axis=1))
            times = np.zeros(len(ix))
            U = np.zeros((4, len(ix)), order="F")
            for t in range(T):
                U[:2] = actions[ix, t].T
                X = BatchEvalUniquePeriodicDiscreteUpdate(
                    self.diagram, self._contexts[k], times, X, U,
                    num_time_steps=self.substeps, input_port_index=self._port,
                    parallelize=self._parallel)
                miss[ix, t] = self.tips_not_in_contact(X)
                xy[ix, t] = self.object_pose_from_states(X)[0]
        return miss, xy
