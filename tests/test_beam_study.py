"""The fingertip's ToF module layout (scenario `fingertip:`) and the beam study's hit counter."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drake_hand.experiments.beam_study import (
    LayoutCaster,
    collision_geometry_unchanged,
    with_layout,
)
from drake_hand.hand.hand_sdf import hand_sdf, module_angles_deg
from drake_hand.hand.plant import make_hand_plant
from drake_hand.scenario import FingertipConfig, ScenarioError, load_scenario

MODELS = Path(__file__).resolve().parents[1] / "models"


def test_default_layout_is_todays_hand():
    """The default fields generate exactly the committed models/hand.sdf (60 deg tilt, 25 deg
    spacing: modules at 22.5 .. 97.5 deg)."""
    assert FingertipConfig() == FingertipConfig(tof_arc_tilt_deg=60.0, tof_spacing_deg=25.0)
    assert hand_sdf(FingertipConfig()) == (MODELS / "hand.sdf").read_text()
    assert module_angles_deg(FingertipConfig()) == [22.5, 47.5, 72.5, 97.5]


def test_a_layout_moves_only_the_module_frames():
    s = with_layout(load_scenario(), 90.0, 35.0)
    assert hand_sdf(s.fingertip) != hand_sdf()
    assert collision_geometry_unchanged(90.0, 35.0)
    # In the plant: the left modules point at 90 -+ 17.5, 52.5 deg from the palmar normal (+x
    # for the left finger at q = 0) toward the distal direction (+y), 15 mm from the arc centre.
    _, _, h, _ = make_hand_plant(s, with_object=False, with_table=False)
    _, _, h0, _ = make_hand_plant(load_scenario(), with_object=False, with_table=False)
    for k, phi in enumerate(module_angles_deg(s.fingertip)):
        X = h.tof_frames[k].GetFixedPoseInBodyFrame()
        d = X.rotation().matrix()[:, 2]
        np.testing.assert_allclose(d, [np.cos(np.deg2rad(phi)), np.sin(np.deg2rad(phi)), 0],
                                   atol=1e-6)
        np.testing.assert_allclose(X.translation() - 0.015 * d, [0, 0.035, 0], atol=1e-6)
    d0 = h0.tof_frames[1].GetFixedPoseInBodyFrame().rotation().matrix()[:, 2]
    assert np.rad2deg(np.arctan2(d0[1], d0[0])) == pytest.approx(47.5, abs=1e-6)


@pytest.mark.parametrize("yaml,field", [
    ("fingertip: {tof_arc_tilt_deg: 190.0}", "fingertip.tof_arc_tilt_deg"),  # 227.5 > 225
    ("fingertip: {tof_arc_tilt_deg: -10.0}", "fingertip.tof_arc_tilt_deg"),
    ("fingertip: {tof_spacing_deg: 15.0}", "fingertip.tof_spacing_deg"),
    ("fingertip: {tof_spacing_deg: 100.0}", "fingertip.tof_spacing_deg"),
])
def test_layout_off_the_fingertip_is_refused(yaml, field):
    # 170 + 37.5 = 207.5 deg is still on the fingertip: accepted
    assert load_scenario(data="fingertip: {tof_arc_tilt_deg: 170.0}").fingertip is not None
    with pytest.raises(ScenarioError) as e:
        load_scenario(data=yaml)
    msg = str(e.value)
    assert field in msg and "\n" not in msg
    assert yaml.split(": ")[-1].strip("{}") in msg


def _caster_and_beam0():
    c = LayoutCaster(load_scenario())
    c.ends(np.zeros(6), (1.0, -1.0, 0.0))  # sets the context; the object far away
    o, d = c.beams.rays_from_plant(c.plant, c.context)
    return c, o[0], d[0]


def test_beam_pointing_at_the_cylinder_hits_it_at_the_closed_form_distance():
    """Left module 0 at q = 0 points at 22.5 deg from +x toward +y; a cylinder of radius 40 mm
    with its axis 90 mm along the beam (in the hand's plane) is hit at 50 mm."""
    c, o, d = _caster_and_beam0()
    r = load_scenario().object.shape.radius
    centre = o + (0.05 + r) * d
    cats, dist = c.ends(np.zeros(6), (centre[0], centre[1], 0.0))
    assert cats[0] == "object"
    assert dist[0] == pytest.approx(0.05, abs=1e-9)


def test_beam_tilted_away_misses_the_cylinder():
    """The same cylinder moved 45 mm sideways (beyond its 40 mm radius) off the beam's line."""
    c, o, d = _caster_and_beam0()
    r = load_scenario().object.shape.radius
    side = np.array([-d[1], d[0], 0.0])
    centre = o + (0.05 + r) * d + (r + 0.005) * side
    cats, _ = c.ends(np.zeros(6), (centre[0], centre[1], 0.0))
    assert cats[0] != "object"
    centre = o + (0.05 + r) * d + (r - 0.005) * side  # 35 mm off: still a hit, farther
    cats, dist = c.ends(np.zeros(6), (centre[0], centre[1], 0.0))
    expected = 0.05 + r - np.sqrt(r * r - (r - 0.005) ** 2)
    assert cats[0] == "object" and dist[0] == pytest.approx(expected, abs=1e-9)


def test_a_straight_finger_beam_ends_on_the_other_fingers_side_or_nothing():
    """Far from everything, the beams of straight fingers end on nothing, the palm or the
    other finger: never on the object."""
    c, _, _ = _caster_and_beam0()
    cats, _ = c.ends(np.zeros(6), (1.0, -1.0, 0.0))
    assert not np.any(cats == "object")
    assert set(cats) <= {"nothing", "palm", "other_finger", "own_finger", "table"}


@pytest.mark.parametrize("args,words", [
    (["--seeds", "10000:10002"], ["--seeds", "10000:10002", "tuning"]),
    (["--tilts", "60,200"], ["fingertip.tof_arc_tilt_deg", "200"]),
    (["--tilts", "sixty"], ["--tilts", "sixty"]),
])
def test_bench_beams_refuses_bad_input_in_one_line(args, words):
    from typer.testing import CliRunner

    from drake_hand.cli import app

    r = CliRunner().invoke(app, ["bench", "beams", *args])
    assert r.exit_code == 2, r.output
    line = r.output.strip()
    assert "\n" not in line and all(w in line for w in words), line
