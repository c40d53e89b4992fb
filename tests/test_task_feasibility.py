"""The estimated hand geometry makes the paper's task feasible (docs/hand_design.md)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.control.grasp import PAD_RADIUS, FingertipKinematics, preset_grasp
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
