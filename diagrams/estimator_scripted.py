"""Example: the simulated station under the scripted approach to the preset grasp, with the
particle filter estimating the object's pose, drawn in Meshcat (blue estimate, orange particles).

    python diagrams/estimator_scripted.py --html /tmp/estimator.html [--sensing tactile]
"""

import argparse

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_hand.experiments.wiring import add_estimator
from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.scripted import add_schedule, approach_schedule
from drake_hand.station.station import MakeHandStation


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--html", help="write a Meshcat HTML replay here")
    ap.add_argument("--sensing", default="proximity", choices=["proximity", "tactile", "fiducial"])
    ap.add_argument("--duration", type=float, default=5.0)
    args = ap.parse_args()

    scenario = load_scenario()
    scenario.estimator.sensing = args.sensing
    meshcat = None
    if args.html:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeHandStation(scenario, meshcat=meshcat))
    add_schedule(builder, station, *approach_schedule(scenario))
    estimator = add_estimator(builder, scenario, station, meshcat)
    diagram = builder.Build()

    sim = StationSimulator(diagram, scenario)
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=30.0)
    sim.initialize()
    est_ctx = estimator.GetMyContextFromRoot(sim.context)
    truth_port = station.GetOutputPort("sim.object_pose")

    def report(t):
        if abs(t * 2 - round(t * 2)) < 1e-6:  # every 0.5 s
            est = estimator.GetOutputPort("object_pose_estimated").Eval(est_ctx)
            cov = estimator.GetOutputPort("object_pose_covariance").Eval(est_ctx).reshape(3, 3)
            true = truth_port.Eval(sim.station_context())
            err = np.linalg.norm(est[:2] - true[:2]) * 1e3
            sd = np.sqrt(np.diag(cov)[:2]) * 1e3
            print(f"t={t:4.1f} s  estimate ({est[0]*1e3:6.1f}, {est[1]*1e3:6.1f}) mm  "
                  f"truth ({true[0]*1e3:6.1f}, {true[1]*1e3:6.1f}) mm  error {err:4.1f} mm  "
                  f"std ({sd[0]:.1f}, {sd[1]:.1f}) mm")

    sim.advance_to(args.duration, callback=report)
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        with open(args.html, "w") as f:
            f.write(meshcat.StaticHtml())
        print(f"wrote {args.html}")


if __name__ == "__main__":
    main()
