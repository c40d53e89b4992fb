"""The MPPI rollout model: its own Drake Diagram (plant + scene graph, no visualizers), built from
the same model files as the station by `add_hand_plant`, usually with a coarser time step.

A rollout starts from the *estimated* state (measured joint angles, measured motor angles, the
estimated object (x, y, theta), upright and at rest, zero velocities), locks the braked joints of
its brake configuration in the model's own context, and applies one motor command per horizon
step (held for `step_duration` = controller.horizon_step, i.e. `substeps` plant steps). It is stepped
directly with `EvalUniquePeriodicDiscreteUpdate` (no Simulator), and reports its cost terms:
the number of fingertips not touching the object after each horizon step and the object's
final (x, y).

`RolloutPool` spreads batches of rollouts over worker processes (multiprocessing, 'fork'), each
owning its own `RolloutModel`; only numpy arrays cross the process boundary. With workers=1 it
runs in-process.
"""

from __future__ import annotations

import multiprocessing as mp
import os

import numpy as np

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


class RolloutModel:
    """One plant + context that runs rollouts in sequence (not thread-safe; one per process)."""

    def __init__(self, scenario: Scenario, time_step: float | None = None,
                 step_duration: float | None = None):
        from pydrake.systems.framework import DiagramBuilder

        from drake_hand.station.plant import add_hand_plant, object_pose

        c = scenario.controller
        self.scenario = scenario
        self.time_step = float(c.rollout_time_step if time_step is None else time_step)
        self.step_duration = float(c.horizon_step if step_duration is None else step_duration)
        self.substeps = max(1, int(round(self.step_duration / self.time_step)))
        builder = DiagramBuilder()
        plant, scene_graph, h = add_hand_plant(builder, scenario, time_step=self.time_step)
        self.diagram = builder.Build()
        self.plant, self.handles = plant, h
        self.context = self.diagram.CreateDefaultContext()
        self.pc = plant.GetMyMutableContextFromRoot(self.context)
        self._desired = plant.get_desired_state_input_port(h.hand)
        self._desired.FixValue(self.pc, np.zeros(4))
        self.lo, self.hi = scenario.servo.position_limits
        self._object_pose = object_pose
        q0 = plant.GetFreeBodyPose(self.pc, h.object_body)
        self._z = q0.translation()[2]
        self._obj_q = h.object_body.floating_positions_start()
        self._tip_bodies = [plant.GetBodyByName(n, h.hand).index() for n in ("left_tip", "right_tip")]
        self._obj_index = h.object_body.index()
        # Fingertip contact from geometry (penetrating point pairs), not from the plant's contact
        # results: those would re-solve the step after each input change.
        self._query_port = scene_graph.get_query_output_port()
        self._sg_context = scene_graph.GetMyContextFromRoot(self.context)
        inspector = scene_graph.model_inspector()
        fid = lambda body: set(plant.GetCollisionGeometriesForBody(body))  # noqa: E731
        self._tip_geoms = [fid(plant.GetBodyByName(n, h.hand)) for n in ("left_tip", "right_tip")]
        self._obj_geoms = fid(h.object_body)
        del inspector
        self.nq = plant.num_positions()
        self.steps_taken = 0

    # ------------------------------------------------------------------ state
    def start_state(self, q6, motors, obj_xytheta) -> np.ndarray:
        """The plant's full state vector for an estimated state (zero velocities)."""
        p, pc, h = self.plant, self.pc, self.handles
        p.SetPositions(pc, np.zeros(self.nq))  # reset; then fill in
        p.SetVelocities(pc, np.zeros(p.num_velocities()))
        for j, v in zip(h.joints, q6):
            j.set_angle(pc, float(v))
        for j, v in zip(h.motors, motors):
            j.set_angle(pc, float(v))
        x, y, th = (list(obj_xytheta) + [0.0])[:3]
        p.SetFreeBodyPose(pc, h.object_body, self._object_pose(self.scenario, (x, y), th))
        return p.GetPositionsAndVelocities(pc).copy()

    def _set_locks(self, brakes) -> None:
        for j, on in zip(self.handles.joints, brakes):
            if on > 0.5 and not j.is_locked(self.pc):
                j.Lock(self.pc)
            elif on <= 0.5 and j.is_locked(self.pc):
                j.Unlock(self.pc)

    def tips_in_contact(self) -> int:
        """Number of fingertips touching (penetrating) the object in the current state (0..2)."""
        query = self._query_port.Eval(self._sg_context)
        touching = [False, False]
        for pair in query.ComputePointPairPenetration():
            a, b = pair.id_A, pair.id_B
            if a in self._obj_geoms:
                a, b = b, a
            elif b not in self._obj_geoms:
                continue
            for i in range(2):
                if a in self._tip_geoms[i]:
                    touching[i] = True
        return int(sum(touching))

    def object_xy(self) -> np.ndarray:
        q = self.plant.GetPositions(self.pc)
        return q[self._obj_q + 4: self._obj_q + 6].copy()

    # ------------------------------------------------------------------ rollouts
    def rollout(self, x0: np.ndarray, brakes, actions: np.ndarray, record: bool = False):
        """Runs one rollout from the full state x0 with brakes (6,) and actions (T, 2).

        Returns (not_in_contact (T,), object_xy (T, 2)): after each horizon step, the number of
        fingertips not touching the object and the object's (x, y).
        """
        p, pc = self.plant, self.pc
        self.context.SetTime(0.0)
        p.SetPositionsAndVelocities(pc, x0)
        self._set_locks(brakes)
        T = actions.shape[0]
        miss = np.zeros(T)
        xy = np.zeros((T, 2))
        u = np.zeros(4)
        for t in range(T):
            u[:2] = np.clip(actions[t], self.lo, self.hi)
            self._desired.FixValue(pc, u)
            for _ in range(self.substeps):
                nxt = p.EvalUniquePeriodicDiscreteUpdate(pc)
                pc.SetDiscreteState(nxt.value())
            self.steps_taken += self.substeps
            miss[t] = 2 - self.tips_in_contact()
            xy[t] = self.object_xy()
        return miss, xy

    def run_batch(self, x0, config_idx, actions):
        """config_idx (n,), actions (n, T, 2) -> (miss (n, T), object_xy (n, T, 2))."""
        n, T = actions.shape[:2]
        miss = np.zeros((n, T))
        xy = np.zeros((n, T, 2))
        for i in range(n):
            miss[i], xy[i] = self.rollout(x0, BRAKE_CONFIGS[int(config_idx[i])], actions[i])
        return miss, xy


# ---------------------------------------------------------------------- worker pool
_WORKER_MODEL: RolloutModel | None = None


def _worker_init(scenario, time_step, step_duration):
    global _WORKER_MODEL
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER_MODEL = RolloutModel(scenario, time_step, step_duration)


def _worker_batch(args):
    x0, config_idx, actions = args
    return _WORKER_MODEL.run_batch(x0, config_idx, actions)


class RolloutPool:
    """Runs batches of rollouts on `workers` processes (each with its own RolloutModel).

    `model` (in-process) is always built too: it makes start states and serves workers=1.
    """

    def __init__(self, scenario: Scenario, workers: int | None = None,
                 time_step: float | None = None, step_duration: float | None = None):
        self.model = RolloutModel(scenario, time_step, step_duration)
        self.workers = int(scenario.controller.workers if workers is None else workers)
        self.time_step = self.model.time_step
        self.step_duration = self.model.step_duration
        self._pool = None
        if self.workers > 1:
            try:
                ctx = mp.get_context("fork")
            except ValueError:  # platforms without fork
                ctx = mp.get_context("spawn")
            self._pool = ctx.Pool(self.workers, initializer=_worker_init,
                                  initargs=(scenario, time_step, step_duration))

    def start_state(self, q6, motors, obj_xytheta) -> np.ndarray:
        return self.model.start_state(q6, motors, obj_xytheta)

    def run(self, x0, config_idx, actions):
        """config_idx (n,), actions (n, T, 2) -> (miss (n, T), object_xy (n, T, 2))."""
        config_idx = np.asarray(config_idx)
        actions = np.asarray(actions, float)
        n = len(config_idx)
        if self._pool is None or n < 2:
            return self.model.run_batch(x0, config_idx, actions)
        # Contiguous chunks: the batch is ordered by configuration, so each worker changes its
        # joint locks only a few times (a lock change makes the next step more expensive).
        parts = np.array_split(np.arange(n), self.workers)
        results = self._pool.map(_worker_batch, [(x0, config_idx[ix], actions[ix]) for ix in parts])
        T = actions.shape[1]
        miss = np.zeros((n, T))
        xy = np.zeros((n, T, 2))
        for ix, (m, p) in zip(parts, results):
            miss[ix], xy[ix] = m, p
        return miss, xy

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
