"""The `drake-hand` command line (typer).

One module per command group, each with a `register(app, bench_app)`: `sim` (the open-loop
station), `experiments` (`trial`, `experiment`), `bench` (`bench pf`, `bench mppi`), `hardware`
(`driver`, `emulate`, `teleop`, `replay`). The library never imports this package; each command
imports what it runs when it runs, so `drake-hand --help` starts quickly.
"""

from __future__ import annotations

import typer

from drake_hand.cli import bench, experiments, hardware, sim

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__.splitlines()[0])
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks that write JSON.")
app.add_typer(bench_app, name="bench")
for _group in (sim, experiments, bench, hardware):
    _group.register(app, bench_app)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
