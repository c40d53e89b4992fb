"""The processes' allocator: `drake-hand` re-executes itself with mimalloc (drake_hand.allocator)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from drake_hand.allocator import ALLOCATOR_ENV, helper_environment, mimalloc_library

CHILD = ("from drake_hand.allocator import reexec_with_mimalloc; "
         "reexec_with_mimalloc(['-c', 'print(\"libmimalloc\" in open(\"/proc/self/maps\").read())']);"
         "print('not re-executed')")


def _run(code: str, **env) -> str:
    e = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", ALLOCATOR_ENV)}
    e.update(env)
    return subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True,
                          check=True).stdout.strip()


@pytest.mark.skipif(mimalloc_library() is None, reason="cmeel-mimalloc is not installed")
def test_reexec_loads_mimalloc_once_and_system_keeps_glibc():
    assert _run(CHILD) == "True"  # replaced by a process that has mimalloc mapped
    assert _run(CHILD, **{ALLOCATOR_ENV: "system"}) == "not re-executed"
    # already preloaded: no second exec (it would loop), the process goes on
    assert _run(CHILD, LD_PRELOAD=mimalloc_library()) == "not re-executed"


def test_the_command_runs_after_its_reexec():
    script = Path(sys.executable).with_name("drake-hand")
    for argv in ([str(script)], [sys.executable, "-m", "drake_hand.cli"]):
        out = subprocess.run([*argv, "--help"], capture_output=True, text=True, check=True)
        assert "Usage: drake-hand" in out.stdout or "Usage: python -m drake_hand.cli" in out.stdout


def test_a_bad_allocator_is_named():
    with pytest.raises(subprocess.CalledProcessError) as e:
        _run(CHILD, **{ALLOCATOR_ENV: "jemalloc"})
    assert ALLOCATOR_ENV in e.value.stderr and "jemalloc" in e.value.stderr


def test_helper_allocator_is_checked_and_preloaded_once(monkeypatch):
    monkeypatch.setenv(ALLOCATOR_ENV, "jemalloc")
    with pytest.raises(ValueError, match=ALLOCATOR_ENV):
        helper_environment()
    monkeypatch.delenv("LD_PRELOAD", raising=False)
    monkeypatch.setenv(ALLOCATOR_ENV, "system")
    env, used = helper_environment()
    assert used == "system" and "LD_PRELOAD" not in env
    lib = mimalloc_library()
    if lib is None:
        pytest.skip("cmeel-mimalloc is not installed")
    env, used = helper_environment("mimalloc")
    assert used == "mimalloc" and env["LD_PRELOAD"] == lib
    # a process that already runs with mimalloc passes its LD_PRELOAD on unchanged (a second
    # copy of the library in one process crashes it)
    monkeypatch.setenv("LD_PRELOAD", lib)
    env, used = helper_environment("mimalloc")
    assert used == "mimalloc" and env["LD_PRELOAD"] == lib
