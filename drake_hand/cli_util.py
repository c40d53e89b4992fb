"""Helpers shared by the `drake-hand` sub-commands: scenario loading, replays, machine info."""

from __future__ import annotations

import json
import os
import platform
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


def write_replay(meshcat, path: Path) -> None:
    """Publishes the recording and writes Meshcat's self-contained HTML replay to `path`."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml())
    typer.echo(f"wrote replay {path} ({path.stat().st_size / 1e6:.1f} MB)")


def machine_info() -> dict:
    """What a benchmark ran on (for the JSON it writes)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "drake": _drake_version(),
        "platform": platform.platform(),
    }


def write_json(path: Path | None, data: dict) -> None:
    if path is None:
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, default=float))
    typer.echo(f"wrote {path}")


def _drake_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("drake")
    except PackageNotFoundError:
        return "unknown"
