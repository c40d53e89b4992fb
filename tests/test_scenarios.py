"""Scenario files: every YAML in diagrams/ builds and simulates; bad input is a clear error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from drake_hand.scenario import ScenarioError, load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
SCENARIOS = sorted(p for p in DIAGRAMS.glob("*.yaml") if not p.name.startswith("hardware"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_scenario_builds_and_simulates(path):
    from drake_hand.experiments.open_loop import run_sim

    s = load_scenario(path)
    final = run_sim(s, 0.3, echo=lambda *a: None)
    assert final["hand.tof_range_measured"].shape == (8,)


def _write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("text, field", [
    ("object: {colour: red}", "colour"),
    ("object: {shape: !Cylinder {radius: -0.01, height: 0.14}}", "radius"),
    ("object: {shape: !Torus {radius: 0.04}}", "Torus"),
    ("tof: {mode: sonar}", "tof.mode"),
    ("estimator: {num_particles: 0}", "estimator.num_particles"),
    ("estimator: {motion_model: kalman}", "estimator.motion_model"),
    ("object: {mass: -1}", "object.mass"),
    ("controller: {stall_decisions: -1}", "controller.stall_decisions"),
    ("controller: {latency: later}", "controller.latency"),
    ("controller: {latency: instant, latency_compensation: true}",
     "controller.latency_compensation"),
    ("controller: {selection: best}", "controller.selection"),
    ("controller: {rollout_contact_approximation: tamsi}",
     "controller.rollout_contact_approximation"),
    ("controller: {rollout_processes: 0}", "controller.rollout_processes"),
    ("estimator: {motion_finger_gains: [-1.0, 0.5]}", "estimator.motion_finger_gains"),
    ("estimator: {motion_finger_gains: [0.0, 0.0]}", "estimator.motion_finger_gains"),
    ("estimator: {motion_finger_gains: [20.0]}", "estimator.motion_finger_gains"),
    ("controller: {horizon_step: 0.15, rollout_time_step: 0.1}", "controller.horizon_step"),
    ("controller: {horizon_step: 0.2, rollout_time_step_beyond_period: 0.15}",
     "controller.rollout_time_step_beyond_period"),
    ("controller: {horizon_step: 0.2, rollout_time_step_beyond_period: 0.05}",
     "controller.rollout_time_step_beyond_period"),
    ("controller: {rollout_time_step_beyond_period: -0.1}",
     "controller.rollout_time_step_beyond_period"),
    ("controller: {realtime_deadline: 1.5}", "controller.realtime_deadline"),
    ("controller: {realtime_chunks: 0}", "controller.realtime_chunks"),
    ("controller: {rollout_damping_growth: 0.5}", "controller.rollout_damping_growth"),
    ("controller: {rollout_damping_growth: 1.25, rollout_object_base: free}",
     "controller.rollout_damping_growth"),
])
def test_bad_scenario_input_names_the_field(tmp_path, text, field):
    with pytest.raises(ScenarioError, match=field):
        load_scenario(_write(tmp_path, text))


def test_cli_reports_bad_scenario_in_one_line(tmp_path):
    p = _write(tmp_path, "object: {shape: !Cylinder {radius: -0.01, height: 0.14}}")
    r = subprocess.run([sys.executable, "-m", "drake_hand.cli", "sim", "--scenario", str(p),
                        "--duration", "0.1"], capture_output=True, text=True)
    assert r.returncode == 2
    lines = [line for line in r.stderr.strip().splitlines() if line]
    assert len(lines) == 1 and "radius" in lines[0] and "Traceback" not in r.stderr


def test_missing_scenario_file_is_a_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.yaml")
