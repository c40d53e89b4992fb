"""The `drake-hand` command line (typer).

One module per command group, each with a `register(app, bench_app)`: `sim` (the open-loop
station), `experiments` (`trial`, `experiment`), `bench` (`bench pf`, `bench mppi`), `hardware`
(`driver`, `emulate`, `teleop`, `replay`). The library never imports this package; each command
imports what it runs when it runs, so `drake-hand --help` starts quickly.
"""

from __future__ import annotations

import sys

import typer

from drake_hand.allocator import reexec_with_mimalloc
from drake_hand.cli import bench, experiments, hardware, sim

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__.splitlines()[0])
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks that write JSON.")
app.add_typer(bench_app, name="bench")
for _group in (sim, experiments, bench, hardware):
    _group.register(app, bench_app)


def main() -> None:
    """The `drake-hand` command: re-executed once with mimalloc preloaded (drake_hand.allocator;
    DRAKE_HAND_ALLOCATOR=system keeps glibc's malloc), then the typer app."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)  # set under `python -m`
    how = ["-m", spec.name.removesuffix(".__main__")] if spec is not None else [sys.argv[0]]
    try:
        reexec_with_mimalloc(how + sys.argv[1:])
    except ValueError as e:  # a bad DRAKE_HAND_ALLOCATOR: one line, before any work
        sys.exit(f"drake-hand: {e}")
    app()


if __name__ == "__main__":
    main()
