"""Helpers shared by the `drake-hand` sub-commands: scenario loading, replays, JSON output."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from drake_hand.scenario import Scenario, ScenarioError, load_scenario


def load_scenario_or_exit(path: Path | None, overrides: str | None = None) -> Scenario:
    """Loads a scenario; on bad input prints one line naming the field and exits with 2."""
    try:
        return load_scenario(path, data=overrides)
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
