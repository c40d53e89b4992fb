"""CPU priority of the threads that simulate the world, so that on a shared machine the
controller's rollout helpers get the cores first.

In a simulated real-time run the station's physics, its sensors and the estimator share the
two cores with the MPPI rollout helpers. The physics is the world, which on the hand costs the
controller nothing; with equal priorities the scheduler gives it a third of the cores while a
decision runs and the decision takes longer than it would on the hand (docs/controller.md).
A thread with a higher nice value yields to them; the simulated clock then falls a little
behind the wall clock during a decision and catches up after it (a real-time trial records by
how much). No pydrake here.
"""

from __future__ import annotations

import os
import threading

# Nice increment given by default to the thread that advances a simulated real-time world
# (`drake-hand trial --realtime`, the emulated hand's physics): measured in docs/controller.md.
SIMULATION_NICE = 10


def lower_thread_priority(increment: int) -> None:
    """Raises the calling thread's nice value by `increment` >= 0 (Linux: a nice value is per
    thread; threads and processes started from the thread afterwards inherit it). Without
    privileges it cannot be lowered again, so the thread keeps it."""
    if increment < 0:
        raise ValueError(f"a nice increment must be >= 0, got {increment}")
    if increment == 0:
        return
    tid = threading.get_native_id()
    os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + increment)
