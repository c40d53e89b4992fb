"""The generalization benchmark's draws and the failure causes told apart from a series."""

from __future__ import annotations

import numpy as np
import pytest

from drake_hand.experiments.failures import failure_cause, failure_counts, outcome_texts
from drake_hand.experiments.generalization import (
    GeneralizationRanges, draw_task, load_ranges, make_generalization_jobs)
from drake_hand.experiments.seeds import parse_seeds
from drake_hand.hand.hand_sdf import PALM_EDGE_Y
from drake_hand.scenario import Box, Cylinder, ScenarioError, load_scenario


def test_draws_per_seed_within_the_ranges():
    base = load_scenario("diagrams/realistic.yaml")
    r = GeneralizationRanges()
    tasks = [draw_task(base, r, seed) for seed in range(10000, 10060)]
    assert draw_task(base, r, 10003)[1] == tasks[3][1]  # the seed's own draw
    shapes = [t["shape"] for _, t in tasks]
    assert 8 <= shapes.count("box") <= 30  # box_fraction 0.3 of 60
    for s, t in tasks:
        assert r.mass[0] <= s.object.mass <= r.mass[1]
        sx, gx = s.object.initial_xy[0], s.object.goal_xy[0]
        assert sx * gx < 0 and r.start_abs_x[0] <= abs(sx) <= r.start_abs_x[1]
        half_y = s.object.shape.size[1] / 2 if t["shape"] == "box" else s.object.shape.radius
        for xy, (lo, hi) in ((s.object.initial_xy, r.start_clearance),
                             (s.object.goal_xy, r.goal_clearance)):
            assert lo <= xy[1] - half_y - PALM_EDGE_Y <= hi  # clear of the palm plate
        if isinstance(s.object.shape, Box):
            assert s.estimator.state == "xytheta"
            assert r.box_side[0] <= s.object.shape.size[0] <= r.box_side[1]
        else:
            assert isinstance(s.object.shape, Cylinder)
            assert r.cylinder_radius[0] <= s.object.shape.radius <= r.cylinder_radius[1]
        # the world's mass spread follows the drawn mass (realistic.yaml: 0.12-0.18 of 0.15)
        lo, hi = s.world.object_mass
        assert lo == pytest.approx(0.8 * s.object.mass) and hi == pytest.approx(1.2 * s.object.mass)
    assert {np.sign(s.object.initial_xy[0]) for s, _ in tasks} == {-1.0, 1.0}
    assert base.object.mass == 0.15  # the base is not changed


@pytest.mark.parametrize("seed", [10000, 10001])  # a cylinder and a box
def test_drawn_start_clearance_is_the_plants_distance_to_the_palm(seed):
    from pydrake.geometry import Role

    from drake_hand.hand.plant import make_hand_plant

    s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
    plant, sg, h, diagram = make_hand_plant(s)
    context = diagram.CreateDefaultContext()
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(context))
    inspector = query.inspector()
    names = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds(Role.kProximity)}
    palm = names["hand::palm_collision"]
    obj = [g for n, g in names.items() if n.startswith("object::")]
    d = min(query.ComputeSignedDistancePairClosestPoints(palm, g).distance for g in obj)
    half_y = task["size_m"][1] / 2 if task["shape"] == "box" else task["size_m"][0]
    assert d == pytest.approx(s.object.initial_xy[1] - half_y - PALM_EDGE_Y, abs=1e-6)


def test_jobs_carry_their_own_scenario(tmp_path):
    base = load_scenario("diagrams/realistic.yaml")
    jobs = make_generalization_jobs(base, GeneralizationRanges(), ["proximity"],
                                    parse_seeds("10000:10003", 0), tmp_path)
    assert len({j.scenario_hash for j in jobs}) == 3
    assert all(j.task["shape"] in ("box", "cylinder") for j in jobs)


def test_bad_ranges_file_names_the_field(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("mass: [0.3, 0.1]\n")
    with pytest.raises(ScenarioError, match="mass"):
        load_ranges(p)
    p.write_text("masses: [0.1, 0.3]\n")
    with pytest.raises(ScenarioError, match="r.yaml"):
        load_ranges(p)


def _trial(sensing, success, est_offset_mm, moved_mm, contact=1.0, t_end=30.0):
    t = np.arange(0.0, t_end + 1e-9, 0.1)
    x = -0.045 + moved_mm * 1e-3 * np.clip((t - (t_end - 10)) / 10, 0, 1)
    true = np.stack([x, np.full_like(t, 0.045)], axis=1)
    est = true + [est_offset_mm * 1e-3, 0.0]
    return {"sensing": sensing, "success": success, "first_contact_time_s": contact,
            "series": {"t": t.tolist(), "true_xy": true.tolist(), "est_xy": est.tolist()}}


def test_failure_causes_from_the_series():
    assert failure_cause(_trial("proximity", True, 30.0, 0.0)) == "success"
    assert failure_cause(_trial("proximity", False, 1.0, 0.0, contact=None)) == "no_contact"
    assert failure_cause(_trial("tactile", False, 20.0, 0.5)) == "estimate_lost"
    assert failure_cause(_trial("proximity", False, 1.0, 0.5)) == "controller_stalled"
    assert failure_cause(_trial("proximity", False, 1.0, 20.0)) == "controller_other"
    over = _trial("proximity", False, 1.0, 0.5)
    over["goal_xy"] = [-0.05, 0.045]  # the object (from -45 mm) ended at -44.5, past -50
    assert failure_cause(over) == "controller_stalled"  # moving right, goal to the left: not past
    over["goal_xy"] = [-0.0447, 0.045]
    over["series"]["true_xy"][0][0] = -0.06  # started left of the goal, ended right of it
    assert failure_cause(over) == "controller_overshoot"
    # ground truth is never lost: a fiducial trial that does not move stalled
    assert failure_cause(_trial("fiducial", False, 20.0, 0.5)) == "controller_stalled"
    counts = failure_counts([_trial("tactile", False, 20.0, 0.5),
                             _trial("tactile", True, 1.0, 5.0)])
    assert counts["tactile"]["estimate_lost"] == 1 and counts["tactile"]["success"] == 1


def test_outcomes_count_lost_estimates_that_still_reached_the_goal():
    won_lost = dict(_trial("proximity", True, 1.0, 5.0), estimate_lost=True)
    failed_lost = dict(_trial("proximity", False, 20.0, 0.5), estimate_lost=True)
    clean = dict(_trial("proximity", True, 1.0, 5.0), estimate_lost=False)
    texts = outcome_texts([won_lost, failed_lost, clean, _trial("tactile", True, 1.0, 5.0)])
    # the causes alone call the first a success: the flag is what tells
    assert texts["proximity"] == ("success 2, estimate_lost 1; estimate lost in 2 of 3 "
                                  "(1 of them reached the goal)")
    assert texts["tactile"] == "success 1"


def _approach_depth_beyond_squeeze(side, abs_x, clearance):
    """(m) how much deeper than the preset grasp's own squeeze a finger link passes into a box
    of `side` started at (-abs_x, clearance from the palm plate) during the approach."""
    from drake_hand.hand.grasp import approach_depth_and_squeeze

    s = load_scenario("diagrams/realistic.yaml")
    s.object.shape = Box(size=[side, side, 0.14])
    s.object.initial_xy = [-abs_x, PALM_EDGE_Y + clearance + side / 2]
    depth, squeeze = approach_depth_and_squeeze(s)
    return depth - squeeze


def test_the_ranges_boxes_are_clipped_by_the_approach_and_45_mm_ones_are_not():
    """The reach limit docs/results/reachable_boxes/ and docs/analysis/box_stall/ rest on: the
    benchmark's smallest box (60 mm) started far from the palm is clipped through its top far
    corner (a finger link passes more than 2 mm deeper into it than the grasp's squeeze), while
    a 45 mm box at the corners and the middle of the start ranges is reached no deeper than the
    squeeze (+0.5 mm)."""
    r = GeneralizationRanges()
    assert _approach_depth_beyond_squeeze(r.box_side[0], 0.045, r.start_clearance[1]) > 0.002
    for abs_x in (r.start_abs_x[0], np.mean(r.start_abs_x), r.start_abs_x[1]):
        for clearance in (r.start_clearance[0], np.mean(r.start_clearance),
                          r.start_clearance[1]):
            excess = _approach_depth_beyond_squeeze(0.045, abs_x, clearance)
            assert excess < 0.0005, (abs_x, clearance, excess)


def test_shapes_select_the_seeds_whose_object_is_of_that_shape(tmp_path):
    base = load_scenario("diagrams/realistic.yaml")
    seeds = parse_seeds("10000:10010", 0)
    every = make_generalization_jobs(base, GeneralizationRanges(), ["proximity"], seeds, tmp_path)
    boxes = make_generalization_jobs(base, GeneralizationRanges(), ["proximity"], seeds, tmp_path,
                                     shapes=("box",))
    assert [j.seed for j in boxes] == [j.seed for j in every if j.task["shape"] == "box"]
    assert 0 < len(boxes) < len(every)
    assert boxes[0].replay_path is not None and all(j.replay_path is None for j in boxes[1:])
