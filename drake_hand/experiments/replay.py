"""Status logs: write / read ``hand_status_t`` LCM logs and replay them through the estimator.

A log is what ``lcm-logger`` writes (or ``write_status_log`` for tests). ``replay_log`` plays
the decoded messages back through ``StatusPlayback`` (a source LeafSystem, zero-order hold of
the newest message at the log's times, t = (utime - first utime) / 1e6) into the particle
filter's ``joint_position_measured`` / ``tof_range_measured`` inputs, advances a Simulator to
each message time and samples ``object_pose_estimated``. With a Meshcat the estimator's layers
and the hand at the logged joint angles with the logged beams are drawn (recordable to HTML).
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_hand.experiments.wiring import add_estimator
from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_status_t
from drake_hand.station.hardware_interface import board_report_time
from drake_hand.station.visualization import add_measured_hand_visualization


def write_status_log(path, messages, channel: str = "HAND_STATUS") -> int:
    """Writes ``messages`` (hand_status_t, or (utime, bytes) pairs) to an LCM log; returns the
    number of events. The event timestamp is the message's utime."""
    import lcm

    log = lcm.EventLog(str(path), "w", overwrite=True)
    n = 0
    try:
        for m in messages:
            if isinstance(m, hand_status_t):
                utime, data = int(m.utime), m.encode()
            else:
                utime, data = int(m[0]), bytes(m[1])
            log.write_event(utime, channel, data)
            n += 1
    finally:
        log.close()
    return n


@dc.dataclass
class StatusLog:
    times: np.ndarray  # (K,) s since the first message
    messages: list  # hand_status_t
    skipped: int = 0  # events on the channel that did not decode

    def array(self, field: str) -> np.ndarray:
        return np.array([np.asarray(getattr(m, field), float) for m in self.messages])


def _events(log):
    """The events of an open ``lcm.EventLog`` up to its end or its first unreadable event
    (reading past the end raises OSError in some lcm versions)."""
    while True:
        try:
            ev = log.read_next_event()
        except OSError:
            return
        if ev is None:
            return
        yield ev


def log_extent(path) -> tuple[int, int, int]:
    """(complete events, bytes they span, file size) of an LCM log; raises what lcm raises on a
    file it cannot open as a log."""
    import lcm

    log = lcm.EventLog(str(path), "r")
    try:
        events = end = 0
        for _ in _events(log):
            events, end = events + 1, log.tell()
        return events, end, log.size()
    finally:
        log.close()


def read_status_log(path, channel: str = "HAND_STATUS") -> StatusLog:
    """Reads the ``channel`` events of an LCM log (other channels are ignored). Times from the
    messages' utime (the event timestamp when utime is 0)."""
    import lcm

    if not Path(path).is_file():
        raise FileNotFoundError(f"log {path} not found")
    log = lcm.EventLog(str(path), "r")
    stamps, msgs, skipped = [], [], 0
    try:
        for ev in _events(log):
            if ev.channel != channel:
                continue
            try:
                m = hand_status_t.decode(ev.data)
            except ValueError:
                skipped += 1
                continue
            msgs.append(m)
            stamps.append(m.utime if m.utime else ev.timestamp)
    finally:
        log.close()
    t = (np.asarray(stamps, float) - (stamps[0] if stamps else 0)) * 1e-6
    order = np.argsort(t, kind="stable")
    return StatusLog(t[order], [msgs[i] for i in order], skipped)


class StatusPlayback(LeafSystem):
    """Source: the newest logged status at the context time (zero-order hold; before the first
    message, the first). Outputs ``joint_position_measured`` (6), ``tof_range_measured`` (8),
    ``motor_position_measured`` (2), ``tof_status`` (8), and ``hw.board_report_time`` (1, s:
    when the driver received the board report the status carries, as the hardware station's
    port of that name), so the estimator weighs each board report once, as on the hand."""

    def __init__(self, log: StatusLog):
        super().__init__()
        self._t = np.asarray(log.times, float)
        self._data = {name: log.array(field) for name, field in (
            ("joint_position_measured", "joint_position"), ("tof_range_measured", "tof_range_mm"),
            ("motor_position_measured", "motor_position"), ("tof_status", "tof_status"))}
        self._data["hw.board_report_time"] = np.array(
            [[board_report_time(m)] for m in log.messages])
        for name, arr in self._data.items():
            self.DeclareVectorOutputPort(name, arr.shape[1],
                                         lambda c, o, a=arr: o.SetFromVector(a[self._k(c)]),
                                         {self.time_ticket()})

    def _k(self, context) -> int:
        return max(0, int(np.searchsorted(self._t, context.get_time() + 1e-9, side="right")) - 1)


def replay_log(scenario, path, meshcat=None, sensing: str | None = None,
               channel: str = "HAND_STATUS", echo=None) -> dict:
    """Replays a status log through the particle filter offline.

    sensing: override ``scenario.estimator.sensing`` (proximity | tactile). Returns dict with
    ``times`` (K,), ``estimates`` (K, 3, object_pose_estimated just after each message time),
    ``log`` (StatusLog). Raises ImportError if the estimator is not available.
    """
    import copy

    from pydrake.systems.analysis import Simulator

    log = read_status_log(path, channel)
    if not log.messages:
        raise ValueError(f"log {path}: no {channel} messages")
    scenario = copy.deepcopy(scenario)
    if sensing is not None:
        if sensing not in ("proximity", "tactile"):
            raise ValueError(f"sensing = {sensing!r}: expected proximity or tactile")
        scenario.estimator.sensing = sensing
    b = DiagramBuilder()
    play = b.AddNamedSystem("status_playback", StatusPlayback(log))
    est = add_estimator(b, scenario, play, meshcat, prefix="")
    if meshcat is not None:
        add_measured_hand_visualization(b, play, scenario, meshcat)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    est_ctx = est.GetMyContextFromRoot(ctx)
    sim.Initialize()
    out = est.GetOutputPort("object_pose_estimated")
    estimates = []
    for k, t in enumerate(log.times):
        sim.AdvanceTo(max(float(t), ctx.get_time()))
        estimates.append(np.array(out.Eval(est_ctx)))
        if echo is not None and (k % 30 == 0 or k == len(log.times) - 1):
            e = estimates[-1]
            echo(f"t {t:6.2f} s | estimate (mm) ({e[0] * 1e3:6.1f}, {e[1] * 1e3:6.1f})")
    return dict(times=log.times, estimates=np.array(estimates), log=log, estimator=est,
                context=est_ctx)
