"""Where and from what a result was measured: the machine, the software versions, the code's
commit, and the scenario's hash (for trial and benchmark JSON)."""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import subprocess
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path


def machine_info() -> dict:
    """CPU model, family and model number, clock (MHz) and cache size as /proc/cpuinfo gives
    them, cores, Python, Drake and numpy versions, platform and the git commit. The CPU's name
    does not tell a VM's speed: the same commit ran 1.7-2.6x slower on a 2-core "AMD EPYC" VM
    (2445 MHz, 512 KB) than on the 2-core Intel Xeon VM before it, and 2.5x faster on a
    2-core "AMD EPYC" of family 26 (2596 MHz, 1024 KB; README, Results)."""
    return dict(_machine_info())


@functools.cache
def _machine_info() -> dict:
    info = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    mhz = info.get("cpu MHz")
    return {
        "cpu": info.get("model name") or platform.processor() or platform.machine(),
        "cpu_family": info.get("cpu family"),
        "cpu_model_number": info.get("model"),
        "cpu_mhz": float(mhz) if mhz else None,
        "cpu_cache": info.get("cache size"),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "drake": _version("drake"),
        "numpy": _version("numpy"),
        "platform": platform.platform(),
        "hostname": platform.node(),
        **git_commit(),
    }


#: The speed probe's work per CPU: a pure-Python loop (13-15 ms on the family-26 VM at its usual
#: speed).
SPEED_PROBE_N = 1_000_000
#: A probe slower than this times the run's fastest marks the machine as slowed at that moment.
SLOW_PROBE_RATIO = 1.25


def speed_probe_ms() -> float:
    """Wall time (ms) of a fixed pure-Python loop on the slowest of this process's CPUs (run
    pinned to each in turn): how fast the machine runs right now. On the shared VMs the same
    code runs up to 2.5x slower for minutes at a time, on one virtual CPU or both, while the
    load average stays near 0 and /proc/stat shows almost no steal time, so neither says when
    a timing was taken in such a spell; timed beside each measurement, this does."""
    def once() -> float:
        t0 = time.perf_counter()
        sum(range(SPEED_PROBE_N))
        return (time.perf_counter() - t0) * 1e3

    try:
        cpus = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return once()
    times = []
    try:
        for cpu in cpus:
            os.sched_setaffinity(0, {cpu})
            times.append(once())
    finally:
        os.sched_setaffinity(0, cpus)
    return max(times)


def cpu_steal_jiffies() -> tuple[int, int] | None:
    """(steal, total) jiffies of all CPUs from /proc/stat, or None where it cannot be read;
    two readings' differences give the share of CPU time the hypervisor took."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
        values = [int(v) for v in fields]
    except (OSError, ValueError, IndexError):
        return None
    return (values[7] if len(values) > 7 else 0), sum(values[:8])


def git_commit() -> dict:
    """{"git_commit": sha or None, "git_dirty": True when the work tree has changes}."""
    root = Path(__file__).resolve().parents[2]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, timeout=10).stdout.strip() or None
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                    cwd=root, capture_output=True, text=True,
                                    timeout=10).stdout.strip()) if sha else None
    except (OSError, subprocess.SubprocessError):
        sha, dirty = None, None
    return {"git_commit": sha, "git_dirty": dirty}


def scenario_yaml(scenario) -> str:
    """The scenario's canonical YAML (every field, `yaml_dump_typed`): what a worker rebuilds
    the scenario from, and what `scenario_hash` hashes."""
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)


def scenario_hash(scenario) -> str:
    """sha256 (hex) of the scenario's canonical YAML dump."""
    return hashlib.sha256(scenario_yaml(scenario).encode()).hexdigest()


def _version(package: str) -> str:
    try:
        return version(package)
    except PackageNotFoundError:
        return "unknown"
