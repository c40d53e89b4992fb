"""Every bad scenario value and CLI argument is refused before any work starts: exit status 2,
one line naming the field (or the argument) and the value, no traceback (issue 13)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from drake_hand.scenario import ScenarioError, load_scenario


def _write(tmp_path, content, name="bad.yaml"):
    p = tmp_path / name
    (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    return p


BAD_SCENARIOS = [
    ("object:\n  mass: heavy\n", "object.mass", "heavy"),  # a string for a number
    ("object:\n  goal_xy: 0.5\n", "object.goal_xy", "0.5"),  # a scalar for a list
    ("object: [\n", "bad.yaml", "line"),  # YAML syntax
    ("object: null\n", "object", "None"),
    ("", "bad.yaml", "empty"),
    ("null\n", "bad.yaml", "empty"),
    ("- 1\n- 2\n", "bad.yaml", "mapping"),
    (bytes(range(128, 256)) * 2, "bad.yaml", "UTF-8"),  # a binary file
    ("object:\n  goal_xy: [.inf, 0.0]\n", "object.goal_xy[0]", "inf"),
    ("tof:\n  noise_std_mm: .nan\n", "tof.noise_std_mm", "nan"),
    ("estimator:\n  update_rate_hz: 0\n", "estimator.update_rate_hz", "0"),
    ("encoders:\n  rate_hz: -30\n", "encoders.rate_hz", "-30"),
    ("servo:\n  kd: -1\n", "servo.kd", "-1"),
    ("controller:\n  c2: 0\n", "controller.c2", "0"),
    ("controller:\n  rollout_planar_damping: [1.0, .nan, 0.05]\n",
     "controller.rollout_planar_damping[1]", "nan"),
    ("estimator:\n  initial_std: [0.005, -0.005, 0.05]\n", "estimator.initial_std[1]", "-0.005"),
    ("task:\n  approach_duration: 0\n", "task.approach_duration", "0"),
    ("controller:\n  samples: 1.5\n", "controller.samples", "1.5"),
    ("plant:\n  time_step: [0.002]\n", "plant.time_step", "0.002"),
    ("tof:\n  mode: 3\n", "tof.mode", "3"),
    ("fingertip:\n  tof_arc_tilt_deg: 200\n", "fingertip.tof_arc_tilt_deg", "200"),
    ("fingertip:\n  tof_spacing_deg: 10\n", "fingertip.tof_spacing_deg", "10"),
    ("fingertip:\n  tof_arc_tilt_deg: .inf\n", "fingertip.tof_arc_tilt_deg", "inf"),
    ("fingertip:\n  tof_spacing_deg: wide\n", "fingertip.tof_spacing_deg", "wide"),
    ("controller:\n  approach_path: shortest\n", "controller.approach_path", "shortest"),
]


@pytest.mark.parametrize("content,field,value", BAD_SCENARIOS,
                         ids=[f"{f}-{i}" for i, (_, f, _) in enumerate(BAD_SCENARIOS)])
def test_bad_scenario_refused_in_one_line_naming_field_and_value(tmp_path, content, field, value):
    with pytest.raises(ScenarioError) as e:
        load_scenario(_write(tmp_path, content))
    msg = str(e.value)
    assert "\n" not in msg and field in msg and value in msg, msg


def test_overrides_are_checked_like_files():
    with pytest.raises(ScenarioError, match=r"tof\.rate_hz = 0"):
        load_scenario(data="tof: {rate_hz: 0}")


def _cli(args, monkeypatch=None):
    from drake_hand.cli import app

    return CliRunner().invoke(app, args)


def _one_error_line(r, *words):
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and r.exception is None or isinstance(r.exception,
                                                                              SystemExit)
    lines = [ln for ln in r.output.strip().splitlines() if ln.startswith("error")]
    assert len(lines) == 1, r.output
    for w in words:
        assert w in lines[0], r.output


@pytest.fixture
def no_trial(monkeypatch):
    """Make any trial / simulation that starts fail the test: refusals come first."""
    import drake_hand.experiments.bench as bench
    import drake_hand.experiments.open_loop as open_loop
    import drake_hand.experiments.trial as trial

    def boom(*a, **k):
        raise AssertionError("work started before the input was checked")

    for mod, name in ((trial, "run_trial"), (open_loop, "run_sim"), (bench, "bench_pf"),
                      (bench, "bench_mppi")):
        monkeypatch.setattr(mod, name, boom)


@pytest.mark.parametrize("args,words", [
    (["trial", "--seed", "-1"], ["--seed", "-1"]),
    (["trial", "--duration", "-1"], ["--duration", "-1"]),
    (["trial", "--duration", "nan"], ["--duration", "nan"]),
    (["trial", "--decisions", "sometimes"], ["--decisions", "sometimes"]),
    (["trial", "--realtime", "--scenario", "diagrams/previous_controller.yaml"],
     ["controller.latency", "instant"]),
    (["trial", "--emulated"], ["--emulated", "--hardware"]),
    (["trial", "--scenario-text", "{tof: {rate_hz: 0}}"], ["tof.rate_hz", "0"]),
    (["experiment", "--scenario-text", "{object: {mass: heavy}}"], ["object.mass", "heavy"]),
    (["generalize", "--scenario-text", "estimator: ["], ["--scenario-text", "malformed"]),
    (["generalize", "--shapes", "box,sphere"], ["--shapes", "sphere"]),
    (["sim", "--duration", "0"], ["--duration", "0"]),
    (["bench", "pf", "--particles", "0"], ["--particles", "0"]),
    (["bench", "pf", "--steps", "-3"], ["--steps", "-3"]),
    (["bench", "mppi", "--repeats", "0"], ["--repeats", "0"]),
    (["bench", "mppi", "--workers", "0"], ["--workers", "0"]),
    (["experiment", "--trials", "0"], ["--trials", "0"]),
    (["emulate", "--duration", "-1"], ["--duration", "-1"]),
    (["emulate", "--realtime-rate", "0"], ["--realtime-rate", "0"]),
])
def test_bad_cli_numbers_refused_in_one_line(no_trial, args, words):
    _one_error_line(_cli(args), *words)


@pytest.mark.parametrize("option", ["--json", "--html"])
def test_unwritable_output_refused_before_the_trial(tmp_path, no_trial, option):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    target = blocker / "out.json"  # a path under a regular file cannot be created
    _one_error_line(_cli(["trial", option, str(target), "--duration", "0.1"]), option,
                    str(target))


def test_bad_scenario_file_refused_by_cli(tmp_path, no_trial):
    p = _write(tmp_path, bytes(range(128, 256)))
    _one_error_line(_cli(["trial", "--scenario", str(p)]), "bad.yaml")


def test_replay_of_truncated_log_is_one_line(tmp_path):
    from drake_hand.experiments.replay import write_status_log
    from drake_hand.hardware.lcmtypes.drake_hand_lcm import hand_status_t

    msgs = []
    for k in range(5):
        m = hand_status_t()
        m.utime = 1_000_000 + k * 33_333
        m.tof_range_mm = [255] * 8
        msgs.append(m)
    path = tmp_path / "s.lcmlog"
    write_status_log(path, msgs)
    data = path.read_bytes()
    assert _cli(["replay", str(path)]).exit_code == 0  # whole log: no warning
    path.write_bytes(data[:-20])  # the last message cut short: replayed up to it, one warning
    r = _cli(["replay", str(path)])
    assert r.exit_code == 0 and "Traceback" not in r.output, r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.startswith("warning")]
    assert len(lines) == 1 and "s.lcmlog" in lines[0] and "truncated" in lines[0], r.output
    assert "replayed 4 messages" in r.output
    path.write_bytes(b"\x01garbage" * 30)  # not a log at all
    _one_error_line(_cli(["replay", str(path)]), "s.lcmlog")
