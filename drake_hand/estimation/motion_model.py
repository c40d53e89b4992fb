"""The particle filter's motion model (paper Sec. III-C): the object's expected displacement for
the executed action, from a physics simulation of hand + object.

`ObjectMotionModel` owns a small MultibodyPlant (its own Diagram, no visualizers) built by
`add_hand_plant(..., finger_position_control=True)`: the finger joints follow a desired state
with a stiff implicit PD, so the *measured* joint motion can be replayed without a controller
(scripted motion, teleoperation and the MPPI controller alike). One call

    displacement(q_prev, q_now, obj_xytheta, duration)

places the object at the estimate (upright, resting on the table, at rest), the fingers at
`q_prev`, drives the joints' desired positions linearly from `q_prev` to `q_now` over `duration`
and returns the simulated object motion (dx, dy, dtheta).

Two details keep it honest and cheap:
  * If no joint moved by more than `still_threshold` (default ~1.5 encoder counts), nothing was
    executed: the displacement is zero and no simulation runs (the common case while holding).
  * The estimate is never exactly where the physics would be at rest (e.g. pads slightly
    penetrating), so the object drifts even under a null action. `subtract_null_drift=True`
    (default) also simulates the null action (q_prev held) and subtracts its drift, so only the
    action's effect is propagated. Costs a second rollout when the hand moves.

Where the time goes (issue 14, measured at 1000 particles on the 2-core machine): a call that
simulates is 2 rollouts x 3 steps of 10 ms (30 Hz updates), about 1.2 ms inside the filter's
step; nine tenths of it is Drake's discrete update (SAP: its model and context built per
solve, the contact problem, the Newton iterations and their allocations), the Python around it
about a tenth. The plant keeps only its contact geometry (the visuals were posed at every
step) and its two idle spools are locked (no tendons in this plant): the first leaves the
displacements unchanged to the bit, the second changes them only by rounding. Coarser steps or
a single rollout would change them outright, so neither is done (the measured options:
docs/results/README.md, "What falls short").
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_hand.hand.kinematics import yaw_from_quaternion
from drake_hand.hand.plant import add_hand_plant, object_pose
from drake_hand.scenario import Scenario

__all__ = ["ObjectMotionModel", "joints_still_threshold"]


def joints_still_threshold(scenario: Scenario) -> float:
    """The largest joint move (rad) that counts as no move: 1.5 counts of the joint encoders."""
    return 1.5 * 2.0 * np.pi / 2 ** scenario.encoders.bits


class ObjectMotionModel:
    """Hand + object + table plant stepped directly (CalcForcedDiscreteVariableUpdate)."""

    def __init__(self, scenario: Scenario, time_step: float = 0.01,
                 still_threshold: float | None = None, subtract_null_drift: bool = True):
        self.scenario = scenario
        self.time_step = float(time_step)
        self.subtract_null_drift = subtract_null_drift
        self.still_threshold = float(joints_still_threshold(scenario) if still_threshold is None
                                     else still_threshold)
        builder = DiagramBuilder()
        plant, scene_graph, h = add_hand_plant(builder, scenario, time_step=self.time_step,
                                               finger_position_control=True)
        _remove_non_contact_geometry(plant, scene_graph)
        self.diagram = builder.Build()
        self.plant, self.handles = plant, h
        # A simulation workspace: every rollout first resets its time, positions, velocities
        # and input (`_start`), so no value carries from one call to the next.
        self.context = self.diagram.CreateDefaultContext()
        self.pc = plant.GetMyMutableContextFromRoot(self.context)
        # This plant has no tendons, so the spools carry nothing: locked, SAP leaves their two
        # velocities out of every solve (0.85-0.9x of a step; the object's motion is the same to
        # rounding, about 1e-16 m).
        for spool in h.motors:
            spool.Lock(self.pc)
        self._desired = plant.get_desired_state_input_port(h.hand)
        # Desired-state layout of the hand instance: actuators in JointActuatorIndex order
        # (the two spools first, then the six finger position actuators), positions then
        # velocities.
        act = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(h.hand)]
        names = [a.joint().name() for a in act]
        self._nact = len(act)
        self._finger_slots = np.array([names.index(j.name()) for j in h.joints])
        self._u = np.zeros(2 * self._nact)
        self._desired.FixValue(self.pc, self._u)
        self._obj_q = h.object_body.floating_positions_start()
        self._object_z = object_pose(scenario, (0.0, 0.0)).translation()[2]  # resting height
        self.nq = plant.num_positions()
        # Index sets as slices where they are contiguous (cheaper to assign).
        self._joint_q = _as_slice([j.position_start() for j in h.joints])
        self._pos_cols = _as_slice(self._finger_slots)
        self._vel_cols = _as_slice(self._nact + self._finger_slots)
        self.nv = plant.num_velocities()
        self._next = plant.AllocateDiscreteVariables()

    def _start_state(self, q6, xytheta) -> np.ndarray:
        """The discrete state (positions, velocities) of a rollout's start: fingers at q6, the
        object at xytheta (upright, on the table), everything else zero and at rest; written
        as Joint.set_angle and SetFreeBodyPose write `object_pose` (quaternion w x y z, then
        position)."""
        x, y, th = (list(xytheta) + [0.0])[:3]
        x0 = np.zeros(self.nq + self.nv)
        x0[self._joint_q] = q6
        o = self._obj_q
        x0[o: o + 4] = RotationMatrix(RollPitchYaw(0.0, 0.0, th)).ToQuaternion().wxyz()
        x0[o + 4: o + 7] = (x, y, self._object_z)
        return x0

    def _object_xytheta(self, x) -> np.ndarray:
        """The object's (x, y, yaw) in the discrete state x."""
        q = x[self._obj_q: self._obj_q + 7]
        return np.array([q[4], q[5], yaw_from_quaternion(*q[:4])])

    def _rollouts(self, q_prev, q_now, xytheta, duration, null: bool) -> list:
        """Object motions (3,) of the action q_prev -> q_now and, with `null`, of the null
        action (q_prev held), from the same start state. Each step is the plant's discrete
        update at a desired finger state (the action's positions interpolated linearly, its
        velocity the mean). The first steps of both are taken before either moves on, so the
        context's position-dependent results (kinematics, geometry) are computed once."""
        p, pc = self.plant, self.pc
        n = max(1, int(round(duration / self.time_step)))
        # Desired states: row k = 1..n the action's step k, row 0 the null action's.
        u = np.zeros((n + 1, 2 * self._nact))
        dq = q_now - q_prev
        u[1:, self._pos_cols] = q_prev + dq * (np.arange(1, n + 1) / n)[:, None]
        u[1:, self._vel_cols] = dq / (n * self.time_step)
        u[0, self._pos_cols] = q_prev

        x0 = self._start_state(q_prev, xytheta)
        start = self._object_xytheta(x0)
        self.context.SetTime(0.0)
        pc.SetDiscreteState(x0)
        fixed, xd = self._desired.FixValue(pc, u[0]), self._next

        def step(u) -> np.ndarray:  # the next discrete state from the context's, at input u
            fixed.GetMutableData().get_mutable_value().SetFromVector(u)  # invalidates caches
            p.CalcForcedDiscreteVariableUpdate(pc, xd)
            return xd.value().copy()

        plans = [list(range(1, n + 1))] + ([[0] * n] if null else [])
        firsts = [step(u[plan[0]]) for plan in plans]
        out = []
        for plan, x in zip(plans, firsts):
            for k in plan[1:]:
                pc.SetDiscreteState(x)
                x = step(u[k])
            d = self._object_xytheta(x) - start
            d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
            out.append(d)
        return out

    def displacement(self, q_prev, q_now, xytheta, duration: float) -> np.ndarray:
        """Expected object motion (dx, dy [m], dtheta [rad]) for joints q_prev -> q_now."""
        q_prev = np.asarray(q_prev, float)
        q_now = np.asarray(q_now, float)
        if not (np.all(np.isfinite(q_prev)) and np.all(np.isfinite(q_now))):
            return np.zeros(3)
        if np.max(np.abs(q_now - q_prev)) <= self.still_threshold:
            return np.zeros(3)
        d = self._rollouts(q_prev, q_now, xytheta, duration, self.subtract_null_drift)
        d = d[0] - d[1] if self.subtract_null_drift else d[0]
        if not np.all(np.isfinite(d)):
            return np.zeros(3)
        return d


def _remove_non_contact_geometry(plant, scene_graph) -> None:
    """Removes the geometries without a proximity role (visuals) from `scene_graph` before
    its first context: the rollouts only query contact, and SceneGraph would otherwise pose
    every visual at every step. The dynamics are unchanged (same displacements to the bit)."""
    inspector = scene_graph.model_inspector()
    for gid in inspector.GetAllGeometryIds():
        if inspector.GetProximityProperties(gid) is None:
            scene_graph.RemoveGeometry(plant.get_source_id(), gid)


def _as_slice(idx):
    """idx (ints) as an equivalent slice when it is a contiguous ascending range."""
    idx = np.asarray(idx, int)
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx
