"""The simulated world's thread yields the cores: its nice value rises, the caller's does not."""

import os
import threading

import pytest

from drake_hand.scheduling import lower_thread_priority


def _nice_of_this_thread() -> int:
    return os.getpriority(os.PRIO_PROCESS, threading.get_native_id())


def test_only_the_calling_thread_is_lowered():
    before = _nice_of_this_thread()
    seen = {}

    def world():
        start = _nice_of_this_thread()
        lower_thread_priority(5)
        seen["delta"] = _nice_of_this_thread() - start
        child = threading.Thread(target=lambda: seen.__setitem__("child",
                                                                 _nice_of_this_thread()))
        child.start()
        child.join()
        seen["after"] = _nice_of_this_thread()

    t = threading.Thread(target=world)
    t.start()
    t.join()
    # at most 19: a thread already near it is capped
    assert seen["delta"] == min(5, 19 - before)
    assert seen["child"] == seen["after"]  # threads started from it inherit it
    assert _nice_of_this_thread() == before


def test_zero_is_a_no_op_and_negative_is_refused():
    before = _nice_of_this_thread()
    lower_thread_priority(0)
    assert _nice_of_this_thread() == before
    with pytest.raises(ValueError, match="-1"):
        lower_thread_priority(-1)
