"""The memory allocator of drake-hand's processes: mimalloc, preloaded with LD_PRELOAD.

Drake's SAP solver builds and frees many small blocks at every discrete step (its SapModel is a
LeafSystem with a fresh Context per solve), and glibc's malloc and free were a third of a
step's time in the rollouts and in the estimator's motion model. mimalloc (the `cmeel-mimalloc`
wheel, a dependency on Linux) makes a rollout step about 0.7x and the filter's full step about
0.8x, with the same results to the bit (an allocator changes no arithmetic). A process can only
change its allocator at start-up, so the `drake-hand` command re-executes itself with it
(`reexec_with_mimalloc`) and the rollout helpers are started with it (`helper_environment`).
`ALLOCATOR_ENV` = "system" keeps glibc's malloc everywhere. No pydrake here: this runs before
anything else is imported.
"""

from __future__ import annotations

import functools
import os
import sys
from importlib import metadata

# Environment variable naming the allocator: "mimalloc" (the default) or "system" (glibc's).
ALLOCATOR_ENV = "DRAKE_HAND_ALLOCATOR"
ALLOCATORS = ("mimalloc", "system")


@functools.cache
def mimalloc_library() -> str | None:
    """The path of libmimalloc.so.N (its soname) from the `cmeel-mimalloc` wheel, None if it
    is not installed (it is a dependency on Linux; elsewhere LD_PRELOAD does not apply). The
    wheel ships libmimalloc.so and .so.N as separate copies: preloading both would start two
    allocators in one process (it crashes), so exactly one is named."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        files = metadata.files("cmeel-mimalloc") or []
    except metadata.PackageNotFoundError:
        return None
    libs = [str(f.locate()) for f in files if f.name.startswith("libmimalloc.so.")]
    libs = sorted((lib for lib in libs if os.path.exists(lib)), key=len)
    return libs[0] if libs else None


def helper_environment(allocator: str | None = None) -> tuple[dict, str]:
    """(environment, allocator used) for a new process: this process's environment with
    mimalloc preloaded when `allocator` (default: $DRAKE_HAND_ALLOCATOR, else "mimalloc") asks
    for it and the library is installed. An LD_PRELOAD that already names a mimalloc (this
    process runs with it) is passed on as it is."""
    allocator = allocator or os.environ.get(ALLOCATOR_ENV) or "mimalloc"
    if allocator not in ALLOCATORS:
        raise ValueError(f"{ALLOCATOR_ENV} must be one of {ALLOCATORS}, got {allocator!r}")
    env = dict(os.environ)
    preload = env.get("LD_PRELOAD", "")
    if "libmimalloc" in preload:
        return env, "mimalloc"  # inherited: "system" cannot undo it
    lib = mimalloc_library() if allocator == "mimalloc" else None
    if lib is None:
        return env, "system"
    env["LD_PRELOAD"] = f"{lib} {preload}".strip()
    return env, "mimalloc"


def reexec_with_mimalloc(argv: list[str]) -> None:
    """Replaces this process by `sys.executable argv...` with mimalloc preloaded, unless it
    already runs with it, the allocator asked for is "system", or mimalloc is not installed
    (then it returns and the caller goes on with glibc's malloc)."""
    if "libmimalloc" in os.environ.get("LD_PRELOAD", ""):
        return
    env, used = helper_environment()
    if used != "mimalloc":
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, *argv], env)
