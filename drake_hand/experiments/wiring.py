"""The one wiring of the trial's systems, and closed loops built from it.

`add_trial_systems(builder, scenario, station)` adds the estimator and the controller to a
builder that holds a station (simulated or hardware: `MakeHandStation`) and connects them by
port name (docs/architecture.md):

    station hand.joint_position_measured, hand.tof_range_measured -> estimator
    estimator object_pose_estimated (or the station's sim.object_pose) -> controller
    station hand.joint_position_measured, hand.motor_position_measured -> controller
    controller motor_position_command, brake_command, motor_current_factor -> station hand.*

The trial (`experiments.trial`), `diagrams/trial_diagram.py`, the closed-loop harness below and
the tests all build their Diagrams with it; `add_estimator` alone serves scripted motion and log
replays.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource

from drake_hand.control.controller import HybridMPPIController, make_controller
from drake_hand.control.visualization import add_controller_visualization
from drake_hand.estimation.particle_filter import make_estimator
from drake_hand.estimation.visualization import add_estimator_visualization
from drake_hand.hand.grasp import motor_angles_for, preset_grasp
from drake_hand.hand.plant import JOINT_NAMES, MOTOR_NAMES, object_pose
from drake_hand.scenario import Scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.station import (
    MakeHandStation,
    add_constant_commands,
    connect_commands,
)


@dc.dataclass
class TrialSystems:
    estimator: object  # ParticleFilterEstimator, or None when the controller reads ground truth
    controller: object  # HybridMPPIController


def add_trial_systems(builder: DiagramBuilder, scenario: Scenario, station, meshcat=None,
                      controller=None, ground_truth_pose: bool = False,
                      truth_offset=None) -> TrialSystems:
    """Adds "estimator" and "controller" (or the given `controller`) and wires them to
    `station` (see the module docstring). `ground_truth_pose=True` feeds the controller the
    station's `sim.object_pose` instead of an estimate (no estimator; simulation only), plus
    `truth_offset` (x m, y m, theta rad) if given: an estimate biased by a known amount. With
    `meshcat`, the estimator's and the controller's Meshcat layers are added too."""
    needs_truth = ground_truth_pose or scenario.estimator.sensing == "fiducial"
    if needs_truth and not station.HasOutputPort("sim.object_pose"):
        raise ValueError("estimator.sensing = 'fiducial' needs ground truth, which only "
                             "the simulated station has (use proximity or tactile on hardware)")
    controller = builder.AddNamedSystem("controller", controller or make_controller(scenario))
    joints = station.GetOutputPort("hand.joint_position_measured")
    builder.Connect(joints, controller.GetInputPort("joint_position_measured"))
    builder.Connect(station.GetOutputPort("hand.motor_position_measured"),
                    controller.GetInputPort("motor_position_measured"))
    connect_commands(builder, station, controller.GetOutputPort("motor_position_command"),
                     controller.GetOutputPort("brake_command"))
    builder.Connect(controller.GetOutputPort("motor_current_factor"),
                    station.GetInputPort("hand.motor_current_factor"))
    estimator = None
    if ground_truth_pose:
        pose = station.GetOutputPort("sim.object_pose")
        if truth_offset is not None:
            biased = builder.AddSystem(Adder(2, 3))
            builder.Connect(pose, biased.get_input_port(0))
            builder.Connect(builder.AddSystem(ConstantVectorSource(
                np.asarray(truth_offset, float))).get_output_port(), biased.get_input_port(1))
            pose = biased.get_output_port()
        builder.Connect(pose, controller.GetInputPort("object_pose_estimated"))
    else:
        estimator = add_estimator(builder, scenario, station, meshcat)
        builder.Connect(estimator.GetOutputPort("object_pose_estimated"),
                        controller.GetInputPort("object_pose_estimated"))
        if scenario.estimator.motion_model == "controller":
            builder.Connect(controller.GetOutputPort("predicted_object_displacement"),
                            estimator.GetInputPort("predicted_object_displacement"))
    if meshcat is not None:
        add_controller_visualization(builder, controller, station, meshcat, scenario)
    return TrialSystems(estimator, controller)


def add_estimator(builder: DiagramBuilder, scenario: Scenario, source, meshcat=None,
                  prefix: str = "hand."):
    """Adds the "estimator" fed by `source`'s `{prefix}joint_position_measured` and
    `{prefix}tof_range_measured` (a station, or a log playback with prefix ""), on the hardware
    station its `hw.board_report_time` (so a board report that two statuses carry is weighed
    once), and in fiducial mode its `sim.object_pose`; with `meshcat`, the estimate and
    particles are drawn."""
    estimator = builder.AddNamedSystem("estimator", make_estimator(scenario))
    for name in ("joint_position_measured", "tof_range_measured"):
        builder.Connect(source.GetOutputPort(prefix + name), estimator.GetInputPort(name))
    if source.HasOutputPort("hw.board_report_time"):  # the hand: one update per board report
        builder.Connect(source.GetOutputPort("hw.board_report_time"),
                        estimator.GetInputPort("sample_time"))
    if scenario.estimator.sensing == "fiducial":
        builder.Connect(source.GetOutputPort("sim.object_pose"),
                        estimator.GetInputPort("object_pose_true"))
    if meshcat is not None:
        add_estimator_visualization(builder, estimator, meshcat, scenario)
    return estimator


class ClosedLoop:
    """Station + HybridMPPIController; object_pose_estimated <- sim.object_pose (ground truth,
    plus `truth_offset` (x m, y m, theta rad) if given).

    `initial=(q6, motors2, obj_xytheta)` starts mid-task (controller in the MPPI phase)."""

    def __init__(self, scenario, controller=None, initial=None, truth_offset=None,
                 **controller_kwargs):
        b = DiagramBuilder()
        self.station = b.AddSystem(MakeHandStation(scenario))
        if controller is None:
            controller_kwargs.setdefault("skip_approach", initial is not None)
            controller = HybridMPPIController(scenario, **controller_kwargs)
        self.controller = add_trial_systems(b, scenario, self.station, controller=controller,
                                            ground_truth_pose=True,
                                            truth_offset=truth_offset).controller
        self.diagram = b.Build()
        self.scenario = scenario
        self.sim = StationSimulator(self.diagram, scenario)
        if initial is not None:
            set_station_state(self.sim, scenario, *initial)
        self.sim.initialize()

    def out(self, name):
        return np.array(self.station.GetOutputPort(name).Eval(self.sim.station_context()))

    def diagnostics(self):
        """The controller's `ControllerDiagnostics`."""
        return self.controller.GetOutputPort("diagnostics").Eval(
            self.controller.GetMyContextFromRoot(self.sim.context))

    def goal_distance(self) -> float:
        return float(np.linalg.norm(self.out("sim.object_pose")[:2]
                                    - np.asarray(self.scenario.object.goal_xy)))

    def tips_in_contact(self) -> int:
        cr = self.station.GetOutputPort("sim.contact_results").Eval(self.sim.station_context())
        return count_tip_contacts(self.sim.plant, cr)

    def advance(self, dt, callback=None):
        self.sim.advance_to(self.sim.context.get_time() + dt, callback)


def count_tip_contacts(plant, contact_results) -> int:
    obj = plant.GetBodyByName("object").index()
    tips = {plant.GetBodyByName(n).index() for n in ("left_tip", "right_tip")}
    found = set()
    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        a, b = info.bodyA_index(), info.bodyB_index()
        if a == obj and b in tips:
            found.add(b)
        elif b == obj and a in tips:
            found.add(a)
    return len(found)


def set_station_state(sim, scenario, q6, motors, obj_xytheta) -> None:
    """Sets the station plant's joints, motors and object pose (at rest) before initialize()."""
    plant, pc = sim.plant, sim.plant_context()
    for n, v in zip(JOINT_NAMES, q6):
        plant.GetJointByName(n).set_angle(pc, float(v))
    for n, v in zip(MOTOR_NAMES, motors):
        plant.GetJointByName(n).set_angle(pc, float(v))
    body = plant.GetBodyByName("object")
    x, y, th = obj_xytheta
    plant.SetFreeBodyPose(pc, body, object_pose(scenario, (x, y), th))
    plant.SetVelocities(pc, np.zeros(plant.num_velocities()))


def settle_grasp(scenario, q6, motors, obj_xytheta, duration=0.6):
    """Runs the station with all brakes on from a constructed state; returns the settled
    (q6, motors, obj) as measured/true (a realistic mid-task start)."""
    sim, st = held_station(scenario, (q6, motors, obj_xytheta), motors, np.ones(6), duration)
    ctx = sim.station_context()
    pc = sim.plant_context()
    q = np.array([sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])
    return (q, np.array(st.GetOutputPort("hand.motor_position_measured").Eval(ctx)),
            np.array(st.GetOutputPort("sim.object_pose").Eval(ctx)))


def held_station(scenario, start, motors, brakes, duration):
    """(simulator, station) after `duration` s of constant commands from `start` =
    (q6, motors, object x y theta)."""
    b = DiagramBuilder()
    st = b.AddSystem(MakeHandStation(scenario))
    add_constant_commands(b, st, motors, brakes)
    sim = StationSimulator(b.Build(), scenario)
    set_station_state(sim, scenario, *start)
    sim.initialize()
    sim.advance_to(duration)
    return sim, st


def mid_task_state(scenario, xy=(0.0, 0.045), squeeze=0.003):
    """A realistic mid-task state: the preset-grasp construction at `xy` (both pads pressing
    `squeeze` into the cylinder), tendons taut, settled in the station for 0.6 s."""
    q = preset_grasp(scenario, xy=xy, squeeze=squeeze)
    m = motor_angles_for(scenario, q)
    return settle_grasp(scenario, q, m, (xy[0], xy[1], 0.0))
