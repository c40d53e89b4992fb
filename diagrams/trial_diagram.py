"""Example: the paper's trial Diagram assembled and run in a page (what `drake-hand trial` does).

    station (simulated hand, MakeHandStation)
      -> estimator (particle filter)  -> controller (approach, then hybrid MPPI) -> station
    plus the Meshcat layers: hand, true object (green), goal (red), beams (station); estimate
    (blue) and particles (orange) (estimator); free joints (magenta) (controller).

    python diagrams/trial_diagram.py --duration 10 --html /tmp/trial.html [--sensing fiducial]

Copy it and change what you need; every connection is by port name (docs/architecture.md).
"""

import argparse

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_hand.experiments.wiring import add_trial_systems
from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.station import MakeHandStation

PHASES = ("approach", "close", "MPPI")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", help="scenario YAML (default: diagrams/default.yaml)")
    ap.add_argument("--sensing", choices=["proximity", "tactile", "fiducial"],
                    help="default: the scenario's (proximity)")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    ap.add_argument("--html", help="write a Meshcat HTML replay here")
    args = ap.parse_args()

    scenario = load_scenario(args.scenario) if args.scenario else load_scenario()
    if args.sensing:
        scenario.estimator.sensing = args.sensing
    meshcat = None
    if args.html:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"meshcat: {meshcat.web_url()}")

    builder = DiagramBuilder()

    # 1. The station: plant + scene graph, encoders, ToF sensors; with meshcat, it draws the
    #    hand, the true object, the goal and the beams. Its subsystem name is "hand_station".
    station = builder.AddSystem(MakeHandStation(scenario, meshcat=meshcat))

    # 2. The estimator and the controller, connected by port name (docs/architecture.md):
    #      station hand.joint_position_measured, hand.tof_range_measured -> estimator
    #        (fiducial mode: also sim.object_pose, the ground truth)
    #      estimator object_pose_estimated -> controller
    #      station hand.joint_position_measured, hand.motor_position_measured -> controller
    #      controller motor_position_command, brake_command -> station hand.* inputs
    #    With meshcat, their layers too: estimate and particles, free joints.
    systems = add_trial_systems(builder, scenario, station, meshcat=meshcat)
    estimator, controller = systems.estimator, systems.controller

    diagram = builder.Build()
    diagram.set_name("drake_hand_trial")

    # 5. Run it. StationSimulator applies the brake commands (joint locks) between steps.
    sim = StationSimulator(diagram, scenario)
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=15.0)
    sim.initialize()
    station_ctx = station.GetMyContextFromRoot(sim.context)
    est_ctx = estimator.GetMyContextFromRoot(sim.context)
    ctl_ctx = controller.GetMyContextFromRoot(sim.context)

    def report(t):
        if abs(t * 2 - round(t * 2)) > 1e-6:  # every 0.5 s
            return
        est = estimator.GetOutputPort("object_pose_estimated").Eval(est_ctx)
        true = station.GetOutputPort("sim.object_pose").Eval(station_ctx)
        diag = controller.GetOutputPort("diagnostics").Eval(ctl_ctx)  # ControllerDiagnostics
        phase = PHASES[diag.phase]
        err = np.linalg.norm(est[:2] - true[:2]) * 1e3
        goal = np.linalg.norm(true[:2] - np.asarray(scenario.object.goal_xy)) * 1e3
        print(f"t={t:5.1f} s  estimate ({est[0] * 1e3:6.1f}, {est[1] * 1e3:6.1f}) mm  "
              f"truth ({true[0] * 1e3:6.1f}, {true[1] * 1e3:6.1f}) mm  error {err:4.1f} mm  "
              f"goal {goal:5.1f} mm  {phase}"
              + (f" (config {diag.config})" if phase == "MPPI" else ""))

    report(0.0)
    sim.advance_to(args.duration, callback=report)

    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        with open(args.html, "w") as f:
            f.write(meshcat.StaticHtml())
        print(f"wrote {args.html}")


if __name__ == "__main__":
    main()
