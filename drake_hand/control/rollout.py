"""The MPPI rollout model: its own Drake Diagram (plant + scene graph, no visualizers), built from
the same model files as the station by `add_hand_plant`, with a coarser time step.

A rollout starts from the *estimated* state (measured joint angles, measured motor angles, the
estimated object (x, y, theta), upright and at rest, zero velocities), holds one brake
configuration over the whole horizon (the braked joints are Locked in that configuration's own
context), and applies one motor command per horizon step (`substeps` plant steps each).
With `controller.rollout_contact_approximation_beyond_period` set to another approximation, or
`controller.rollout_time_step_beyond_period` to a coarser time step, the steps after the first
control period run in a second rollout Diagram with it (`_RolloutModel`; the same model and
state layout), continued from the first one's state.

With `controller.workers` = 1 (the default) each sample is stepped in its configuration's own
context (`CalcForcedDiscreteVariableUpdate`; as fast per step as a batch call, without its
context clone per call); with more threads rollouts run through
`BatchEvalUniquePeriodicDiscreteUpdate`, one call per (configuration, horizon step) over that
configuration's samples (the GIL is released). With `controller.rollout_processes` = P > 1 the engine
starts P persistent helper processes, each building its own rollout Diagram and contexts from
the scenario: every batch is split sample by sample into P parts, one per helper, with one
exchange of arrays per batch, while this process only waits (no per-call barriers; the drake
wheel's OpenMP threads spin-wait at theirs, docs/controller.md). This also keeps the GIL free
for the Diagram's thread when a controller decides in a background thread. `local=True` makes
this process compute part 0 itself beside P - 1 helpers (the previous split).

The helpers run with mimalloc (`drake_hand.allocator`; `ALLOCATOR_ENV` = "system" turns it
off): the SAP step allocates and frees many small blocks (its SapModel is a LeafSystem with a
fresh Context per step), and glibc's malloc and free were a third of a step's time; with
mimalloc a step costs about 0.7x (docs/controller.md). The allocator changes no result: the
rollouts are bitwise those of this process (`tests/test_rollout.py`), and results are
identical to one process. Fingertip contact is read
from the batch states with vectorized planar kinematics (pad centres vs the object's outline),
so no contact results or geometry queries are evaluated per rollout.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import weakref
from multiprocessing.connection import Connection

import numpy as np
from pydrake.common import Parallelism
from pydrake.systems.analysis import BatchEvalUniquePeriodicDiscreteUpdate
from pydrake.systems.framework import DiagramBuilder

from drake_hand.allocator import ALLOCATOR_ENV, helper_environment
from drake_hand.hand.kinematics import (
    PlanarHandKinematics,
    pad_gaps,
    yaw_from_quaternion,
)
from drake_hand.hand.plant import add_hand_plant, object_pose
from drake_hand.scenario import ObjectConfig, Scenario

NUM_CONFIGS = 9


def brake_configuration(k: int) -> np.ndarray:
    """Brakes (6, 1 = engaged) of configuration k in 0..8: joint k // 3 of the left finger and
    joint k % 3 of the right finger are free, every other joint is braked."""
    b = np.ones(6)
    b[k // 3] = 0.0
    b[3 + k % 3] = 0.0
    return b


BRAKE_CONFIGS = np.array([brake_configuration(k) for k in range(NUM_CONFIGS)])


def rollout_planar_damping(scenario: Scenario) -> np.ndarray:
    """The rollout object's PlanarJoint damping (N s/m, N s/m, N m s): the scenario's
    `controller.rollout_planar_damping`, with `rollout_damping_scaling` "friction_load" scaled
    by the object's nominal table friction load (mu_table * mass) over the default object's."""
    c, o = scenario.controller, scenario.object
    damping = np.asarray(c.rollout_planar_damping, float)
    if c.rollout_damping_scaling == "friction_load":
        o0 = ObjectConfig()
        damping = damping * (o.mu_table * o.mass) / (o0.mu_table * o0.mass)
    return damping


#: m: a fingertip pad this close to the object's surface (or inside it) touches it, for the
#: rollout cost's contact term and for the approach's close step (controller.py).
CONTACT_TOLERANCE = 0.001


class RolloutEngine:
    """Runs batches of rollouts of the rollout Diagram (see the module docstring)."""

    def __init__(self, scenario: Scenario, workers: int | None = None,
                 contact_tolerance: float = CONTACT_TOLERANCE, processes: int | None = None,
                 local: bool | None = None, allocator: str | None = None):
        """processes: P (default controller.rollout_processes). local: this process computes
        part 0 itself (default: only when P = 1, i.e. no helpers at all); False with P = 1
        runs the rollouts in one helper. allocator: the helpers' ("mimalloc", "system";
        default $DRAKE_HAND_ALLOCATOR or "mimalloc")."""
        c = scenario.controller
        self.processes = int(c.rollout_processes if processes is None else processes)
        self.local = (self.processes == 1) if local is None else bool(local)
        env, self.allocator = helper_environment(allocator)
        count = self.processes - int(self.local)
        if count == 0:
            self.allocator = None  # no helpers: every rollout runs in this process
        self._helpers = _start_helpers(scenario, count, workers, env)
        self.scenario = scenario
        self.time_step = float(c.rollout_time_step)
        self.workers = int(c.workers if workers is None else workers)
        self._parallel = Parallelism(self.workers)
        self.contact_tolerance = contact_tolerance
        self.object_base = c.rollout_object_base
        # The first control period's steps (what executes before the next decision) use
        # rollout_contact_approximation at rollout_time_step; the rest of the lookahead, if
        # rollout_contact_approximation_beyond_period or rollout_time_step_beyond_period
        # names another, a second plant with it (the same model and state layout).
        near = (c.rollout_contact_approximation, self.time_step)
        far = (c.rollout_contact_approximation_beyond_period or near[0],
               float(c.rollout_time_step_beyond_period or near[1]))
        self.near_horizon_steps = max(1, int(round(1.0 / (c.rate_hz * c.horizon_step))))
        self._models = [_RolloutModel(scenario, time_step, approximation, c.horizon_step)
                        for approximation, time_step in ([near] if far == near
                                                         else [near, far])]
        first = self._models[0]
        self.diagram, self.plant, self.handles = first.diagram, first.plant, first.handles
        h = self.handles
        self.lo, self.hi = scenario.servo.position_limits
        self.nq = self.plant.num_positions()
        self._planar = (self.plant.GetJointByName("object_planar")
                        if self.object_base == "planar" else None)
        self._obj_q = (self._planar.position_start() if self._planar is not None
                       else h.object_body.floating_positions_start())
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

    def advance(self, x0, config: int, actions, damping_scale: float = 1.0) -> np.ndarray:
        """The positions after holding each of `actions` (T, 2; motor commands, rad) for one
        horizon step in configuration `config`, from x0, in this process, at rest (zero
        velocities, as every rollout start: a joint moving now may be locked in another
        configuration's context)."""
        self.set_damping_scale(damping_scale)
        actions = np.clip(np.asarray(actions, float), self.lo, self.hi)
        x = self._step_direct(int(config), np.asarray(x0, float), actions[None])[:, -1, 0]
        x[self.nq:] = 0.0
        return x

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
    def run(self, x0, config_idx, actions, damping_scale: float = 1.0):
        """config_idx (n,), actions (n, T, 2) -> (not_in_contact (n, T), object_xy (n, T, 2)).
        damping_scale multiplies the planar object's damping (`rollout_planar_damping`) for
        this batch (the controller's `rollout_damping_growth`).

        With helper processes, sample i goes to part i % P (part 0 is computed here, or by the
        first helper with `local=False`)."""
        config_idx = np.asarray(config_idx, int)
        actions = np.asarray(actions, float)
        helpers = self._helpers.connections() if self._helpers is not None else []
        if not helpers or (self.local and len(config_idx) < 2):
            return self.run_local(x0, config_idx, actions, damping_scale)
        first = int(self.local)  # the part the first helper computes
        parts = len(helpers) + first
        x0 = np.asarray(x0, float)
        busy = [(p, conn) for p, conn in enumerate(helpers, start=first)
                if len(config_idx[p::parts])]
        for p, conn in busy:
            conn.send((x0, config_idx[p::parts], actions[p::parts], damping_scale))
        miss = np.zeros(actions.shape[:2])
        xy = np.zeros(actions.shape[:2] + (2,))
        if self.local:
            miss[0::parts], xy[0::parts] = self.run_local(x0, config_idx[0::parts],
                                                          actions[0::parts], damping_scale)
        for p, conn in busy:
            result = conn.recv()
            if isinstance(result, BaseException):
                raise RuntimeError(f"rollout helper process failed: {result!r}")
            miss[p::parts], xy[p::parts] = result
        return miss, xy

    def close(self) -> None:
        """Stops the helper processes (also done when the engine is garbage collected)."""
        if self._helpers is not None:
            self._helpers.close()
            self._helpers = None

    def run_local(self, x0, config_idx, actions, damping_scale: float = 1.0):
        """`run` in this process only: with one thread, each sample is stepped directly in its
        configuration's context (`CalcForcedDiscreteVariableUpdate`, no context clones); with
        more, one BatchEval call per (configuration, horizon step) over the samples."""
        self.set_damping_scale(damping_scale)
        config_idx = np.asarray(config_idx, int)
        actions = np.clip(np.asarray(actions, float), self.lo, self.hi)
        n, T = actions.shape[:2]
        nx = len(x0)
        states = np.zeros((nx, T, n))  # the state after each horizon step
        for k in np.unique(config_idx):
            ix = np.flatnonzero(config_idx == k)
            if self.workers == 1:
                states[:, :, ix] = self._step_direct(k, x0, actions[ix])
            else:
                states[:, :, ix] = self._step_batch(k, x0, actions[ix])
        flat = states.reshape(nx, T * n)
        miss = self.tips_not_in_contact(flat).reshape(T, n).T
        xy = self.object_pose_from_states(flat)[0].reshape(T, n, 2).transpose(1, 0, 2)
        return miss.astype(float), xy

    def set_damping_scale(self, scale: float) -> None:
        """The planar object's damping in every rollout context: `rollout_planar_damping(...)`
        times `scale` (a joint parameter of each context; set only when it changes)."""
        for m in self._models:
            m.set_damping_scale(float(scale))

    def _model(self, t: int) -> "_RolloutModel":
        """The rollout model of horizon step t (the second one beyond the first period)."""
        return self._models[0 if t < self.near_horizon_steps else -1]

    def plant_steps_per_rollout(self, horizon: int) -> int:
        """Plant steps of one rollout over `horizon` horizon steps."""
        return sum(self._model(t).substeps for t in range(horizon))

    def _step_direct(self, k, x0, actions):
        n, T = actions.shape[:2]
        out = np.zeros((len(x0), T, n))
        u = np.zeros(4)
        # Horizon step t's diagram, context, discrete-state buffer and fixed input value.
        per_step = [(m.diagram, m.contexts[k], m.discrete[k], m.inputs[k], m.substeps)
                    for m in map(self._model, range(T))]
        for i in range(n):
            x = np.asarray(x0, float)
            for t, (diagram, ctx, ds, u_value, substeps) in enumerate(per_step):
                u[:2] = actions[i, t]
                u_value.GetMutableData().get_mutable_value().SetFromVector(u)
                for _ in range(substeps):
                    ctx.SetDiscreteState(x)
                    diagram.CalcForcedDiscreteVariableUpdate(ctx, ds)
                    x = ds.get_vector(0).CopyToVector()
                out[:, t, i] = x
        return out

    def _step_batch(self, k, x0, actions):
        n, T = actions.shape[:2]
        out = np.zeros((len(x0), T, n))
        X = np.asfortranarray(np.repeat(np.asarray(x0, float)[:, None], n, axis=1))
        times = np.zeros(n)
        U = np.zeros((4, n), order="F")
        for t in range(T):
            model = self._model(t)
            U[:2] = actions[:, t].T
            X = BatchEvalUniquePeriodicDiscreteUpdate(
                model.diagram, model.contexts[k], times, X, U,
                num_time_steps=model.substeps, input_port_index=model.port,
                parallelize=self._parallel)
            out[:, t] = X
        return out


class _RolloutModel:
    """One rollout Diagram (plant + scene graph with the given time step and contact
    approximation) and a context per brake configuration (its braked joints Locked), with the
    desired-state input fixed in each; `substeps` plant steps make one horizon step."""

    def __init__(self, scenario: Scenario, time_step: float, contact_approximation: str,
                 horizon_step: float):
        self.substeps = max(1, int(round(horizon_step / time_step)))
        object_base = scenario.controller.rollout_object_base
        builder = DiagramBuilder()
        # A planar object never touches the table (its damping stands in for the friction).
        plant, _, h = add_hand_plant(builder, scenario, time_step=time_step,
                                     with_table=object_base == "free",
                                     object_base=object_base,
                                     planar_damping=rollout_planar_damping(scenario),
                                     contact_approximation=contact_approximation)
        self.port = builder.ExportInput(plant.get_desired_state_input_port(h.hand), "desired")
        self._damping = rollout_planar_damping(scenario)
        self._damping_scale = 1.0
        self._planar = (plant.GetJointByName("object_planar") if object_base == "planar"
                        else None)
        self.diagram = builder.Build()
        self.plant, self.handles = plant, h
        self.contexts, self.inputs, self.discrete = [], [], []
        for k in range(NUM_CONFIGS):
            ctx = self.diagram.CreateDefaultContext()
            pc = plant.GetMyMutableContextFromRoot(ctx)
            for joint, on in zip(h.joints, BRAKE_CONFIGS[k]):
                if on:
                    joint.Lock(pc)
            self.inputs.append(self.diagram.get_input_port(0).FixValue(ctx, np.zeros(4)))
            self.discrete.append(self.diagram.AllocateDiscreteVariables())
            self.contexts.append(ctx)

    def set_damping_scale(self, scale: float) -> None:
        if scale == self._damping_scale:
            return
        if self._planar is None:
            raise ValueError("a rollout damping scale needs the planar rollout object "
                             "(controller.rollout_object_base: planar)")
        for ctx in self.contexts:
            self._planar.SetDampingVector(self.plant.GetMyMutableContextFromRoot(ctx),
                                          self._damping * scale)
        self._damping_scale = scale


class _Helpers:
    """The helper processes of one RolloutEngine and their connections. Each is a fresh
    interpreter (`python -m drake_hand.control.rollout_helper FD`, not a fork: no forked Drake
    threads, and no re-import of the caller's __main__) talking over a socket pair; started at
    construction (they build their Diagrams meanwhile) and waited for at the first batch."""

    def __init__(self, scenario: Scenario, count: int, workers: int | None, env: dict):
        self._conns, self._procs, self._ready = [], [], False
        self._preload = env.get("LD_PRELOAD", "")
        for _ in range(count):
            here, there = socket.socketpair()
            proc = subprocess.Popen(
                [sys.executable, "-m", "drake_hand.control.rollout_helper", str(there.fileno())],
                pass_fds=(there.fileno(),), env=env)
            there.close()
            conn = Connection(here.detach())
            try:
                conn.send((scenario, workers))
            except OSError:  # it exited already; connections() reports it at the first batch
                pass
            self._conns.append(conn)
            self._procs.append(proc)
        self._finalizer = weakref.finalize(self, _stop, self._conns, self._procs)

    def connections(self) -> list:
        if not self._ready:
            for conn in self._conns:
                try:
                    msg = conn.recv()
                except (EOFError, OSError) as e:  # it exited (or crashed) before answering
                    msg = EOFError(f"the helper process exited ({e!r})")
                if isinstance(msg, BaseException):
                    hint = (f" (it ran with LD_PRELOAD={self._preload}; {ALLOCATOR_ENV}=system "
                            f"starts it with the system allocator)"
                            if "libmimalloc" in self._preload else "")
                    raise RuntimeError(f"rollout helper process failed to start: {msg!r}{hint}")
            self._ready = True
        return self._conns

    def close(self) -> None:
        self._finalizer()


def _start_helpers(scenario, count: int, workers, env: dict) -> _Helpers | None:
    return _Helpers(scenario, count, workers, env) if count > 0 else None


def _stop(conns, procs) -> None:
    for conn in conns:
        try:
            conn.send(None)
        except (OSError, ValueError):
            pass
    for proc in procs:
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    for conn in conns:
        conn.close()


def serve_helper(conn) -> None:
    """A helper process's loop: receives (scenario, workers), builds a single-process engine,
    answers (x0, idx, actions, damping_scale) batches with (miss, xy) until it receives None
    or the connection closes."""
    try:
        scenario, workers = conn.recv()
        engine = RolloutEngine(scenario, workers=workers, processes=1)
    except BaseException as e:  # report, do not hang the controller
        conn.send(e)
        return
    conn.send("ready")
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        try:
            result = engine.run_local(*msg)
        except Exception as e:
            result = e
        try:
            conn.send(result)
        except OSError:  # the controller's process has gone
            return
