"""`MakeHandStation`: the one factory for the simulated and the hardware hand station.

Both Diagrams export the same `hand.*` ports (docs/architecture.md):
  inputs  hand.motor_position_command (2, rad), hand.brake_command (6, 0/1),
          hand.motor_current_factor (2, optional: the Goal Current / servo.current_limit);
  outputs hand.joint_position_measured (6, rad), hand.tof_range_measured (8, mm),
          hand.motor_position_measured (2, rad), hand.tof_status (8).
The simulated one also exports `sim.*` ground truth, which no estimator or controller reads
(except the estimator's fiducial mode, the paper's ground-truth baseline).

Brakes: joint locks cannot be toggled inside a Diagram (drake#20571). The station exports the
brake command through a pass-through; `StationSimulator` (brakes.py) reads it between short
`AdvanceTo` steps and locks/unlocks the plant's joints. An engaged brake holds its joint rigidly.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, PassThrough

from drake_hand.hand.kinematics import yaw_from_quaternion
from drake_hand.hand.plant import add_hand_plant
from drake_hand.hardware.config import ServoConfig
from drake_hand.scenario import Scenario
from drake_hand.sensing.beams import BeamGeometry
from drake_hand.sensing.encoders import QuantizedPositionSampler, joint_encoder_offsets
from drake_hand.sensing.tof_system import ToFSensorSystem
from drake_hand.station.hardware_interface import MakeHardwareInterface, current_factor_input

STATION_NAME = "hand_station"


class MotorCommandLimiter(LeafSystem):
    """The servo's command path: clamps goals to the position limits and moves the spools'
    desired position toward the goal at no more than the profile velocity (the Dynamixel's
    Profile Velocity register), as the servo's own trajectory generator does.

    Input `motor_position_command` (2, rad). Outputs `desired_state` (4: [theta_d; 0]) for the
    plant's implicit-PD spools and `clamped` (2, 1 where the goal was outside the limits or not
    finite). The desired position is discrete state, updated every `period` s and initialized
    from the input `motor_position` (the spools' actual angles), so a simulation started
    mid-task does not first wind the spools back to zero.

    Input `motor_current_factor` (2, optional; 1 when unconnected): the Goal Current as a
    multiple of servo.current_limit, clipped to [0, servo.current_boost_max] (not finite: 1;
    the hardware driver also keeps it >= 1, against a sender that leaves the field 0).
    The plant's spools are limited at current_limit * current_boost_max (`add_hand_plant`'s
    effort_scale); a lower factor is applied as the servo's current loop would, by keeping the
    desired angle within factor * current_limit * torque_constant / kp (rad) of the spool's
    angle, so the PD's stall torque is the factor's current.
    """

    def __init__(self, servo: ServoConfig, period: float = 0.005):
        super().__init__()
        self._lo, self._hi = servo.position_limits
        self._step = servo.profile_velocity * period if servo.profile_velocity > 0 else np.inf
        self._factor_max = servo.current_boost_max
        self._lead_per_factor = servo.current_limit * servo.torque_constant / servo.kp  # rad
        self.DeclareVectorInputPort("motor_position_command", 2)
        self.DeclareVectorInputPort("motor_position", 2)
        self._factor = self.DeclareVectorInputPort("motor_current_factor", 2)
        self._desired = self.DeclareDiscreteState(2)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclareVectorOutputPort("desired_state", 4, self._calc_desired,
                                     {self.xd_ticket(),
                                      self.get_input_port(1).ticket(), self._factor.ticket()})
        self.DeclareVectorOutputPort("clamped", 2, self._clamped)

    def goal(self, context) -> np.ndarray:
        u = self.get_input_port(0).Eval(context)
        return np.clip(np.where(np.isfinite(u), u, self._lo), self._lo, self._hi)

    def _initialize(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._desired).SetFromVector(
            self.get_input_port(1).Eval(context))

    def _update(self, context, discrete_state):
        d = context.get_discrete_state(self._desired).get_value()
        goal = self.goal(context)
        discrete_state.get_mutable_vector(self._desired).SetFromVector(
            d + np.clip(goal - d, -self._step, self._step))

    def current_factor(self, context) -> np.ndarray:
        """The Goal Current factor in effect (2), clipped as the class docstring says."""
        return np.clip(current_factor_input(self._factor, context), 0.0, self._factor_max)

    def _calc_desired(self, context, output: BasicVector):
        d = np.array(context.get_discrete_state(self._desired).get_value())
        f = self.current_factor(context)
        below = f < self._factor_max
        if below.any():
            theta = self.get_input_port(1).Eval(context)
            lead = f * self._lead_per_factor
            d = np.where(below, np.clip(d, theta - lead, theta + lead), d)
        output.SetFromVector(np.concatenate([d, np.zeros(2)]))

    def _clamped(self, context, output: BasicVector):
        u = self.get_input_port(0).Eval(context)
        output.SetFromVector(((u < self._lo) | (u > self._hi) | ~np.isfinite(u)).astype(float))


class ObjectPoseOutput(LeafSystem):
    """Ground truth: the object's planar pose [x, y, theta] (m, rad) from the plant state."""

    def __init__(self, plant, handles):
        super().__init__()
        self._body = handles.object_body
        self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("pose_xytheta", 3, self._calc)
        q_start = self._body.floating_positions_start()
        self._q = slice(q_start, q_start + 7)

    def _calc(self, context, output):
        q = self.get_input_port(0).Eval(context)[self._q]  # [qw qx qy qz x y z]
        output.SetFromVector([q[4], q[5], yaw_from_quaternion(*q[:4])])


def MakeHandStation(scenario: Scenario, meshcat=None, hardware: bool = False, lcm=None,
                    hardware_config=None):
    """The hand station Diagram (simulated, or the LCM interface to the real hand).

    hardware=True returns the interface to the driver process (drake_hand.hardware), with the
    same `hand.*` ports and no `sim.*` ports; `lcm` is the DrakeLcm to use and
    `hardware_config` the driver's settings (default: diagrams/hardware_config.yaml).
    """
    if hardware:
        diagram = MakeHardwareInterface(scenario, meshcat=meshcat, lcm=lcm,
                                        hardware_config=hardware_config)
        diagram.set_name(STATION_NAME)
        return diagram
    builder = DiagramBuilder()
    plant, scene_graph, handles = add_hand_plant(builder, scenario,
                                                 effort_scale=scenario.servo.current_boost_max)
    plant.set_name("plant")
    num_states = plant.num_multibody_states()

    limiter = builder.AddNamedSystem("motor_command_limiter", MotorCommandLimiter(scenario.servo))
    builder.Connect(limiter.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(handles.hand))
    builder.ExportInput(limiter.get_input_port(0), "hand.motor_position_command")
    builder.ExportInput(limiter.GetInputPort("motor_current_factor"), "hand.motor_current_factor")
    spools = builder.AddNamedSystem("spool_angles", MatrixGain(
        np.eye(num_states)[handles.motor_q_index]))
    builder.Connect(plant.get_state_output_port(), spools.get_input_port())
    builder.Connect(spools.get_output_port(), limiter.get_input_port(1))

    brakes = builder.AddNamedSystem("brake_command", PassThrough(6))
    builder.ExportInput(brakes.get_input_port(), "hand.brake_command")
    builder.ExportOutput(brakes.get_output_port(), "sim.brake_command")

    enc = scenario.encoders
    joints = builder.AddNamedSystem("joint_encoders", QuantizedPositionSampler(
        num_states, handles.joint_q_index, 2 ** enc.bits, enc.rate_hz,
        offset=joint_encoder_offsets(enc)))
    builder.Connect(plant.get_state_output_port(), joints.get_input_port(0))
    builder.ExportOutput(joints.get_output_port(0), "hand.joint_position_measured")

    motors = builder.AddNamedSystem("motor_encoders", QuantizedPositionSampler(
        num_states, handles.motor_q_index, scenario.servo.counts_per_revolution, enc.rate_hz))
    builder.Connect(plant.get_state_output_port(), motors.get_input_port(0))
    builder.ExportOutput(motors.get_output_port(0), "hand.motor_position_measured")

    tof = builder.AddNamedSystem(
        "tof_sensors", ToFSensorSystem(BeamGeometry.from_plant(plant, scene_graph, handles),
                                       scenario.tof))
    builder.Connect(scene_graph.get_query_output_port(), tof.get_input_port(0))
    builder.ExportOutput(tof.GetOutputPort("range_measured"), "hand.tof_range_measured")
    builder.ExportOutput(tof.GetOutputPort("status"), "hand.tof_status")

    pose = builder.AddNamedSystem("object_pose", ObjectPoseOutput(plant, handles))
    builder.Connect(plant.get_state_output_port(), pose.get_input_port(0))
    builder.ExportOutput(pose.get_output_port(0), "sim.object_pose")
    builder.ExportOutput(plant.get_state_output_port(), "sim.plant_state")
    builder.ExportOutput(scene_graph.get_query_output_port(), "sim.query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "sim.contact_results")
    builder.ExportOutput(tof.GetOutputPort("range_true"), "sim.tof_range_true")
    builder.ExportOutput(tof.GetOutputPort("beam_origins"), "sim.tof_beam_origins")
    builder.ExportOutput(tof.GetOutputPort("beam_hits"), "sim.tof_beam_hits")
    builder.ExportOutput(limiter.GetOutputPort("clamped"), "sim.motor_command_clamped")

    if meshcat is not None:
        from drake_hand.station.visualization import add_station_visualization

        add_station_visualization(builder, plant, scene_graph, tof, meshcat, scenario)

    diagram = builder.Build()
    diagram.set_name(STATION_NAME)
    return diagram


def station_plant(station):
    """The MultibodyPlant inside a simulated station (None for the hardware interface)."""
    return station.GetSubsystemByName("plant") if station.HasSubsystemNamed("plant") else None


def connect_commands(builder, station, motor_position_command, brake_command) -> None:
    """Connects two output ports (2 motor goals, rad; 6 brakes, 1 = engaged) to the station's
    `hand.motor_position_command` and `hand.brake_command` inputs."""
    builder.Connect(motor_position_command, station.GetInputPort("hand.motor_position_command"))
    builder.Connect(brake_command, station.GetInputPort("hand.brake_command"))


def add_constant_commands(builder, station, motors=(0.0, 0.0), brakes=(1.0,) * 6):
    """Constant sources ("motor_command_source", "brake_command_source") on the station's
    command inputs; returns them (their values can be changed in a context)."""
    m = builder.AddNamedSystem("motor_command_source",
                               ConstantVectorSource(np.asarray(motors, float)))
    b = builder.AddNamedSystem("brake_command_source",
                               ConstantVectorSource(np.asarray(brakes, float)))
    connect_commands(builder, station, m.get_output_port(), b.get_output_port())
    return m, b
