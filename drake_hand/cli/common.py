"""Helpers shared by the `drake-hand` sub-commands: scenario loading, replays, JSON output."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import typer

from drake_hand.scenario import Scenario, ScenarioError, load_scenario, with_calibration


def load_scenario_or_exit(path: Path | None, overrides: str | None = None,
                          calibration: Path | None = None) -> Scenario:
    """Loads a scenario (with a ToF calibration file on top); on bad input prints one line
    naming the field and exits with 2."""
    try:
        s = load_scenario(path, data=overrides, data_name="--scenario-text")
        return with_calibration(s, calibration) if calibration is not None else s
    except ScenarioError as e:
        typer.echo(f"error: {e}", err=True)
        raise typer.Exit(code=2)


def write_replay(meshcat, path: Path, result: dict | None = None) -> None:
    """Publishes the recording and writes Meshcat's self-contained HTML replay to `path`, with
    a legend of the colours (and `result`'s outcome and errors)."""
    from drake_hand.experiments.replay_page import with_legend

    meshcat.StopRecording()
    meshcat.PublishRecording()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(with_legend(meshcat.StaticHtml(), result))
    typer.echo(f"wrote replay {path} ({path.stat().st_size / 1e6:.1f} MB)")


def write_json(path: Path | None, data: dict) -> None:
    if path is None:
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, default=float))
    typer.echo(f"wrote {path}")


def fail(message: str, code: int = 2):
    """Print ``error: message`` (one line) and exit with ``code`` (2: bad input)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=code)


def check_number(option: str, value, *, positive: bool = False, minimum: float | None = None):
    """Refuse (exit 2, one line) a non-finite `value`, or one <= 0 (`positive`) or below
    `minimum`; None passes (an unset option). Returns `value`."""
    if value is None:
        return value
    why = None
    if not math.isfinite(value):
        why = "must be a finite number"
    elif positive and value <= 0:
        why = "must be > 0"
    elif minimum is not None and value < minimum:
        why = f"must be >= {minimum:g}"
    if why:
        fail(f"{option} = {value!r}: {why}")
    return value


def check_writable(option: str, path: Path | None, directory: bool = False) -> None:
    """Refuse (exit 2, one line) an output path that cannot be written, before any work: its
    folder is created if missing; an existing file must be writable."""
    if path is None:
        return
    p = Path(path)
    folder = p if directory else p.parent
    if not directory and p.is_dir():
        fail(f"{option} = {str(p)!r}: is a directory")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        fail(f"{option} = {str(p)!r}: cannot create folder {str(folder)!r} "
             f"({e.strerror or e})")
    if not os.access(folder, os.W_OK | os.X_OK) or (p.exists() and not directory
                                                     and not os.access(p, os.W_OK)):
        fail(f"{option} = {str(p)!r}: not writable")
