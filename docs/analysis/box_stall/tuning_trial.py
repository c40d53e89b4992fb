"""The closed loop of a generalization tuning seed, as the box-stall probes start it: the
seed's drawn task on `diagrams/realistic.yaml` with proximity sensing, its world drawn from the
seed (with `world_overrides` replacing drawn values), the trial Diagram and an initialized
StationSimulator. Imported by the scripts beside it (`python docs/analysis/box_stall/X.py`).
"""
from drake_hand.experiments.generalization import GeneralizationRanges, draw_task
from drake_hand.experiments.trial import _seeded, build_trial_diagram
from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.world import sample_world


def start_closed_loop(seed: int, calibration: str | None = None, world_overrides=None):
    """(task, world, parts, sim) for tuning seed `seed` (< 10000); `calibration` sets
    `estimator.calibration`, `world_overrides` {name: value} replace the drawn world's."""
    assert seed < 10000, "tuning seeds only"
    s, task = draw_task(load_scenario("diagrams/realistic.yaml"), GeneralizationRanges(), seed)
    s.estimator.sensing = "proximity"
    s = _seeded(s, seed)
    if calibration is not None:
        s.estimator.calibration = calibration
    world = sample_world(s.world, seed)
    world.update(world_overrides or {})
    parts = build_trial_diagram(s, world=world)
    sim = StationSimulator(parts.diagram, s)
    sim.initialize()
    return task, world, parts, sim
