"""The `drake-hand` command line (typer).

Each area registers its own sub-commands through a `register(app)` function so that this file
stays a table of contents: station (`sim`), estimation (`bench pf`), control and experiments
(`trial`, `experiment`, `bench mppi`), hardware (`driver`, `emulate`, `teleop`, `replay`).
"""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__.splitlines()[0])
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks that write JSON.")
app.add_typer(bench_app, name="bench")

# Modules that contribute commands; each defines register(app, bench_app).
_COMMAND_MODULES = [
    "drake_hand.station.commands",
    "drake_hand.estimation.commands",
    "drake_hand.control.commands",
    "drake_hand.experiments.commands",
    "drake_hand.hardware.commands",
]


def _register_all() -> None:
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:  # the area has no commands yet
                continue
            raise
        module.register(app, bench_app)


_register_all()


def main() -> None:
    app()


if __name__ == "__main__":
    main()
