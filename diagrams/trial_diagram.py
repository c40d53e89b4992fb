"""Example: the paper's trial Diagram assembled step by step (what build_trial_diagram does).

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

from drake_hand.control.controller import DIAG_CONFIG, DIAG_PHASE, make_controller
from drake_hand.control.visualization import ControllerVisualizer
from drake_hand.estimation.particle_filter import make_estimator
from drake_hand.estimation.visualization import EstimatorVisualizer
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

    # 2. The estimator reads only hand.* ports (fiducial mode: also the ground truth).
    estimator = builder.AddNamedSystem("estimator", make_estimator(scenario))
    builder.Connect(station.GetOutputPort("hand.joint_position_measured"),
                    estimator.GetInputPort("joint_position_measured"))
    builder.Connect(station.GetOutputPort("hand.tof_range_measured"),
                    estimator.GetInputPort("tof_range_measured"))
    if scenario.estimator.sensing == "fiducial":
        builder.Connect(station.GetOutputPort("sim.object_pose"),
                        estimator.GetInputPort("object_pose_true"))

    # 3. The controller: measured joints and motors, the estimated pose -> motor and brake
    #    commands. With `estimator.motion_model: controller` its predicted object displacement
    #    is the estimator's motion model input (by default the estimator replays the joints).
    controller = builder.AddNamedSystem("controller", make_controller(scenario))
    builder.Connect(station.GetOutputPort("hand.joint_position_measured"),
                    controller.GetInputPort("joint_position_measured"))
    builder.Connect(station.GetOutputPort("hand.motor_position_measured"),
                    controller.GetInputPort("motor_position_measured"))
    builder.Connect(estimator.GetOutputPort("object_pose_estimated"),
                    controller.GetInputPort("object_pose_estimated"))
    if scenario.estimator.motion_model == "controller":
        builder.Connect(controller.GetOutputPort("predicted_object_displacement"),
                        estimator.GetInputPort("predicted_object_displacement"))
    builder.Connect(controller.GetOutputPort("motor_position_command"),
                    station.GetInputPort("hand.motor_position_command"))
    builder.Connect(controller.GetOutputPort("brake_command"),
                    station.GetInputPort("hand.brake_command"))

    # 4. Meshcat layers of the estimator and the controller.
    if meshcat is not None:
        est_vis = builder.AddNamedSystem("estimator_visualizer",
                                         EstimatorVisualizer(meshcat, scenario))
        builder.Connect(estimator.GetOutputPort("object_pose_estimated"),
                        est_vis.GetInputPort("object_pose_estimated"))
        builder.Connect(estimator.GetOutputPort("particles"), est_vis.GetInputPort("particles"))
        ctl_vis = builder.AddNamedSystem("controller_visualizer",
                                         ControllerVisualizer(meshcat, scenario))
        builder.Connect(controller.GetOutputPort("diagnostics"),
                        ctl_vis.GetInputPort("diagnostics"))
        builder.Connect(controller.GetOutputPort("brake_command"),
                        ctl_vis.GetInputPort("brake_command"))
        builder.Connect(station.GetOutputPort("hand.joint_position_measured"),
                        ctl_vis.GetInputPort("joint_position_measured"))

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
        diag = controller.GetOutputPort("diagnostics").Eval(ctl_ctx)
        phase = PHASES[int(diag[DIAG_PHASE])]
        err = np.linalg.norm(est[:2] - true[:2]) * 1e3
        goal = np.linalg.norm(true[:2] - np.asarray(scenario.object.goal_xy)) * 1e3
        print(f"t={t:5.1f} s  estimate ({est[0] * 1e3:6.1f}, {est[1] * 1e3:6.1f}) mm  "
              f"truth ({true[0] * 1e3:6.1f}, {true[1] * 1e3:6.1f}) mm  error {err:4.1f} mm  "
              f"goal {goal:5.1f} mm  {phase}"
              + (f" (config {int(diag[DIAG_CONFIG])})" if phase == "MPPI" else ""))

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
