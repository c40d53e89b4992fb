"""The estimated hand geometry makes the paper's task feasible (docs/hand_design.md)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.hand.grasp import preset_grasp
from drake_hand.hand.kinematics import (
    PAD_RADIUS,
    FingertipKinematics,
    PlanarHandKinematics,
)
from drake_hand.scenario import load_scenario


@pytest.mark.parametrize("x", [-0.045, -0.02, 0.0, 0.02, 0.045])
def test_both_pads_can_pinch_the_cylinder_along_the_path(x):
    s = load_scenario()
    kin = FingertipKinematics.make(s)
    xy = np.array([x, 0.045])
    q = preset_grasp(s, xy, squeeze=0.0, kin=kin)
    assert np.all(q >= -1e-9) and np.all(q <= np.pi / 2 + 1e-9)
    centers = kin.pad_centers(q)
    normals = kin.pad_normals(q)
    R = s.object.shape.radius
    for c, n in zip(centers, normals):
        v = xy - c
        assert np.linalg.norm(v) == pytest.approx(R + PAD_RADIUS, abs=1e-3)
        # The object is in front of the module arc (within 30 degrees of its centre line).
        assert n @ v / np.linalg.norm(v) > np.cos(np.deg2rad(30))
    # Contacts on opposite sides: a pinch, not both pads on one side.
    assert centers[0][0] < x < centers[1][0]


def test_hand_sdf_is_the_generators_output(tmp_path):
    """models/hand.sdf is written by models/generate_hand_sdf.py (its constants are the hand's
    dimensions): editing one without the other fails here."""
    import subprocess
    import sys
    from pathlib import Path

    models = Path(__file__).resolve().parents[1] / "models"
    out = tmp_path / "hand.sdf"
    subprocess.run([sys.executable, str(models / "generate_hand_sdf.py"), str(out)], check=True)
    assert out.read_text() == (models / "hand.sdf").read_text()


def test_start_grasp_reach_matches_the_stall_analysis():
    """The analysis in docs/hand_design.md: with the start grasp's distal joints braked, the
    near pad cannot touch the cylinder beyond x = +28.5 mm (the goal is +45 mm), so the task
    needs a mid-task brake change. Checked with the model's own kinematics: sweeping j0 of the
    left finger at the preset grasp's curls."""
    s = load_scenario()
    kin = FingertipKinematics.make(s)
    q = preset_grasp(s, kin=kin)
    R = s.object.shape.radius + PAD_RADIUS
    sweep = np.tile(q, (181, 1))
    sweep[:, 0] = np.deg2rad(np.linspace(0, 90, 181))
    c = PlanarHandKinematics(s).pad_centers(sweep)[:, 0]  # (181, 2) left pad
    phi = np.deg2rad(np.linspace(-90, 90, 361))
    ox = c[:, None, 0] + R * np.cos(phi)[None]
    oy = c[:, None, 1] + R * np.sin(phi)[None]
    best = np.max(np.where(oy >= s.object.shape.radius, ox, -np.inf))
    assert 0.024 < best < 0.033 < s.object.goal_xy[0]


@pytest.mark.parametrize("x", [-0.03, 0.0, 0.03])
def test_box_grasp_puts_the_pads_on_opposite_faces_at_one_height(x):
    """A box's preset grasp: each pad `squeeze` into its face (pad_gaps = -squeeze), both on one
    normal of the faces (no couple), within the faces; its inscribed circle would put a pad
    far inside the box at some of these positions."""
    from drake_hand.hand.grasp import FACE_MARGIN
    from drake_hand.hand.kinematics import pad_gaps

    s = load_scenario("diagrams/square_prism.yaml")
    kin = FingertipKinematics.make(s)
    xy = np.array([x, 0.055])
    q = preset_grasp(s, xy, squeeze=0.002, kin=kin)
    c = kin.pad_centers(q)
    np.testing.assert_allclose(pad_gaps(c, xy, 0.0, s.object.shape), [-0.002, -0.002], atol=5e-4)
    half = s.object.shape.size[1] / 2
    heights = c[:, 1] - xy[1]  # along the x-facing faces (yaw 0)
    assert abs(heights[0] - heights[1]) < 1e-3
    assert np.all(np.abs(heights) <= half - FACE_MARGIN + 1e-4)
    assert c[0][0] < x - half and c[1][0] > x + half  # on the -x and +x faces


@pytest.mark.parametrize("seed", [11, 36, 60])
def test_box_grasp_keeps_each_pad_on_its_own_side_when_the_far_face_is_out_of_reach(seed):
    """Generalization tuning seeds whose box's far face (83-86 mm from the hand's bisecting
    plane) lies beyond the far finger's hook (its pad centre reaches |x| = 110 mm): the preset
    grasp keeps each pad beyond its own face (the far pad at its joint limits, pressing deeper
    than `squeeze`) instead of letting both pads settle on the near face, where both contact
    residuals are met (docs/analysis/box_stall/README.md)."""
    from drake_hand.experiments.generalization import GeneralizationRanges, draw_task

    s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
    assert task["shape"] == "box"
    kin = FingertipKinematics.make(s)
    c = kin.pad_centers(preset_grasp(s, kin=kin))
    x, half = s.object.initial_xy[0], s.object.shape.size[0] / 2
    assert abs(x) + half > 0.082  # the case: the far face beyond the hook's reach
    assert c[0][0] < x - half and c[1][0] > x + half  # on the -x and +x sides


@pytest.mark.parametrize("seed,over_curl", [(17, True), (7, False), (0, False)])
def test_least_overlap_approach_over_curls_only_where_it_clears_the_box_corner(seed, over_curl):
    """Generalization tuning seeds: box 17's far finger reaches its face as a hook short of the
    joint limits (middle 1.33 rad), and curling the distal joints to their limit first takes
    its pad past the top far corner at the grasp's own squeeze (2.1-2.3 mm deep instead of
    4.7 mm); box 7's hook is at the limits, where no path of the finger avoids the corner, and
    the cylinder of seed 0 is reached cleanly distal first (over-curl would pass 3.8 mm into
    it): both keep distal-first. The chosen steps end at the grasp."""
    from drake_hand.experiments.generalization import GeneralizationRanges, draw_task
    from drake_hand.hand.grasp import (
        approach_overlaps,
        approach_sequence,
        approach_stages,
        brake_sequence_to,
        motor_angles_for,
    )
    from drake_hand.hand.hand_sdf import JOINT_UPPER_LIMIT

    s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
    q = preset_grasp(s)
    plain, curled = approach_overlaps(s, [approach_stages(q), approach_stages(q, over_curl=True)])
    assert (curled < plain - 0.0005) == over_curl, (plain, curled)
    s.controller.approach_path = "least_overlap"
    steps = approach_sequence(s, q)
    np.testing.assert_allclose(steps[-1][0], motor_angles_for(s, q))
    if over_curl:
        assert task["shape"] == "box" and len(steps) == 4
        assert plain > 0.004 and curled < 0.0025
        first = np.zeros(6)
        first[[2, 5]] = JOINT_UPPER_LIMIT
        np.testing.assert_allclose(steps[0][0], motor_angles_for(s, first))
        np.testing.assert_array_equal(steps[0][1], [1, 1, 0, 1, 1, 0])
    else:
        expected = brake_sequence_to(s, q)
        assert len(steps) == len(expected) == 3
        for (m, b), (m2, b2) in zip(steps, expected):
            np.testing.assert_array_equal(m, m2)
            np.testing.assert_array_equal(b, b2)
