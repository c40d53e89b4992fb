"""Builds the hand + object + table MultibodyPlant (shared by the station, estimator and MPPI).

Actuation is modelled with Drake's own elements: a spool body per finger on its own revolute
joint, driven by an implicit-PD actuator (the servo's position loop; effort limit = the current
limit's torque), a unilateral `AddTendonConstraint` from the spool to the three finger joints
(the tendon pulls, never pushes) and the SDF's `RevoluteSpring`s (return springs).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import FixedOffsetFrame, PdControllerGains

from drake_hand.hand.models import (
    HAND_URL,
    TABLE_URL,
    make_parser,
    object_half_height,
    object_sdf,
)
from drake_hand.hand.hand_sdf import hand_sdf
from drake_hand.scenario import FingertipConfig, Scenario

SIDES = ("left", "right")
JOINT_NAMES = tuple(f"{s}_j{i}" for s in SIDES for i in range(3))
MOTOR_NAMES = tuple(f"{s}_motor" for s in SIDES)
TOF_FRAME_NAMES = tuple(f"{s}_tof{k}" for s in SIDES for k in range(4))
TIP_BODY_NAMES = tuple(f"{s}_tip" for s in SIDES)
HAND_PLANE_Z = 0.07  # m, the plane of the fingers (see models/hand.sdf)


@dc.dataclass(frozen=True)
class HandHandles:
    """Indices into a plant built by `add_hand_plant` (valid for that plant only)."""

    hand: object  # ModelInstanceIndex
    object: object | None
    table: object | None
    joints: tuple  # 6 finger Joint objects, in JOINT_NAMES order
    motors: tuple  # 2 spool Joint objects
    tof_frames: tuple  # 8 Frame objects
    object_body: object | None
    joint_q_index: np.ndarray  # (6,) positions of the finger joints in the plant's q
    motor_q_index: np.ndarray  # (2,)
    tendon_ids: tuple


def plant_config(scenario: Scenario, time_step: float | None = None,
                 contact_approximation: str | None = None) -> MultibodyPlantConfig:
    """The plant's config: the scenario's `plant` section unless `time_step` or
    `contact_approximation` ("sap", "similar", "lagged") override it (the rollout model)."""
    return MultibodyPlantConfig(
        time_step=scenario.plant.time_step if time_step is None else time_step,
        discrete_contact_approximation=(scenario.plant.discrete_contact_approximation
                                        if contact_approximation is None
                                        else contact_approximation),
        contact_model="point",
        use_sampled_output_ports=False,
        penetration_allowance=0.001,
    )


def add_hand_plant(builder, scenario: Scenario, *, with_object: bool = True,
                   with_table: bool = True, time_step: float | None = None,
                   object_collision: bool = True, finger_position_control: bool = False,
                   object_base: str = "free", planar_damping=(40.0, 40.0, 0.05),
                   contact_approximation: str | None = None, effort_scale: float = 1.0):
    """Adds plant + scene graph to `builder`, loads hand, table and object, finalizes.

    Returns (plant, scene_graph, HandHandles). The object's default pose is the scenario's
    initial pose, resting on the table; the finger joints and motors default to 0.

    object_base="planar" (a coarser model, for rollouts) puts the object on a PlanarJoint in
    the table plane instead of a free body resting on feet; the table's Coulomb friction is
    then approximated by the joint's viscous damping `planar_damping` (N s/m, N s/m, N m s).

    contact_approximation overrides the scenario's plant.discrete_contact_approximation.

    effort_scale multiplies the spools' effort limit (servo.current_limit * torque_constant):
    the station passes servo.current_boost_max and limits the current below it itself.

    finger_position_control=True makes a kinematic-hand variant for models that replay
    measured joint motion (e.g. the estimator's motion model): every finger joint gets a stiff
    implicit-PD actuator of the scenario's `estimator.motion_finger_gains` (p in N m / rad, d in
    N m s / rad; effort limit 5 N m) and the tendons are left out. The `hand` instance's
    desired state is in actuator order, spools first: [motors2, q6, v_motors2, v6].
    """
    plant, scene_graph = AddMultibodyPlant(
        plant_config(scenario, time_step, contact_approximation), builder)
    parser = make_parser(plant)
    if scenario.fingertip == FingertipConfig():
        (hand,) = parser.AddModels(url=HAND_URL)  # models/hand.sdf, the same text
    else:
        (hand,) = parser.AddModelsFromString(hand_sdf(scenario.fingertip), "sdf")
    table = parser.AddModels(url=TABLE_URL)[0] if with_table else None
    obj = None
    if with_object:
        (obj,) = parser.AddModelsFromString(
            object_sdf(scenario.object, collision=object_collision,
                       feet=object_base == "free"), "sdf")
        if object_base == "planar":
            from pydrake.multibody.tree import PlanarJoint

            body = plant.GetBodyByName("object", obj)
            plane = plant.AddFrame(FixedOffsetFrame(
                "table_plane", plant.world_frame(),
                RigidTransform([0, 0, object_half_height(scenario.object.shape)])))
            plant.AddJoint(PlanarJoint("object_planar", plane, body.body_frame(),
                                       damping=np.asarray(planar_damping, float)))
        elif object_base != "free":
            raise ValueError(f"object_base must be 'free' or 'planar', got {object_base!r}")
    if finger_position_control:
        kp, kd = (float(g) for g in scenario.estimator.motion_finger_gains)
        for name in JOINT_NAMES:
            joint = plant.GetJointByName(name, hand)
            actuator = plant.AddJointActuator(f"{name}_position", joint, 5.0)
            actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    # Friction means what the scenario says: both sides of the object-table and object-pad
    # contacts get the scenario's coefficient (Drake combines a and b as 2ab/(a+b)).
    if table is not None:
        set_friction(plant, scene_graph, plant.GetBodyByName("table", table),
                     scenario.object.mu_table)
    for name in TIP_BODY_NAMES:
        set_friction(plant, scene_graph, plant.GetBodyByName(name, hand),
                     scenario.object.mu_fingertip)
    handles = _configure(plant, scenario, hand, obj, table,
                         tendons=not finger_position_control, effort_scale=effort_scale)
    return plant, scene_graph, handles


def set_friction(plant: MultibodyPlant, scene_graph, body, mu: float) -> None:
    """Sets the Coulomb friction (static = dynamic = `mu`) of every collision geometry of
    `body` (before the plant's first context)."""
    from pydrake.geometry import RoleAssign
    from pydrake.multibody.plant import CoulombFriction

    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        props = inspector.GetProximityProperties(gid)
        props = type(props)(props)  # a copy to edit
        props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def make_hand_plant(scenario: Scenario, **kwargs):
    """A stand-alone (plant, scene_graph, handles, diagram) for kinematics or rollouts."""
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph, handles = add_hand_plant(builder, scenario, **kwargs)
    diagram = builder.Build()
    return plant, scene_graph, handles, diagram


def _configure(plant: MultibodyPlant, scenario: Scenario, hand, obj, table,
               tendons: bool = True, effort_scale: float = 1.0) -> HandHandles:
    joints = tuple(plant.GetJointByName(n, hand) for n in JOINT_NAMES)
    motors = tuple(plant.GetJointByName(n, hand) for n in MOTOR_NAMES)
    tendon = scenario.tendon
    servo = scenario.servo
    tendon_ids = []
    for s, motor in enumerate(motors if tendons else ()):
        finger = joints[3 * s: 3 * s + 3]
        # l = sum_i r_i q_i - r_s theta + r_s slack >= 0: the finger takes up what the spool winds.
        tendon_ids.append(plant.AddTendonConstraint(
            joints=[j.index() for j in finger] + [motor.index()],
            a=list(tendon.moment_arms) + [-tendon.spool_radius],
            offset=tendon.spool_radius * tendon.slack,
            lower_limit=0.0,
            upper_limit=np.inf,
        ))
    for motor in motors:
        actuator = plant.GetJointActuatorByName(motor.name(), hand)
        actuator.set_controller_gains(PdControllerGains(p=servo.kp, d=servo.kd))
        actuator.set_effort_limit(servo.current_limit * servo.torque_constant * effort_scale)
    object_body = None
    if obj is not None:
        object_body = plant.GetBodyByName("object", obj)
    plant.Finalize()
    if object_body is not None and object_body.is_floating_base_body():
        plant.SetDefaultFloatingBaseBodyPose(object_body, initial_object_pose(scenario))
    elif object_body is not None:
        planar = plant.GetJointByName("object_planar", obj)
        planar.set_default_translation(scenario.object.initial_xy)
        planar.set_default_rotation(scenario.object.initial_theta)
    return HandHandles(
        hand=hand, object=obj, table=table, joints=joints, motors=motors,
        tof_frames=tuple(plant.GetFrameByName(n, hand) for n in TOF_FRAME_NAMES),
        object_body=object_body,
        joint_q_index=np.array([j.position_start() for j in joints]),
        motor_q_index=np.array([m.position_start() for m in motors]),
        tendon_ids=tuple(tendon_ids),
    )


def object_pose(scenario: Scenario, xy, theta: float = 0.0) -> RigidTransform:
    """Pose of the object resting on the table with its axis at `xy` (m) and yaw `theta`."""
    z = object_half_height(scenario.object.shape)
    return RigidTransform(RollPitchYaw(0, 0, theta), [xy[0], xy[1], z])


def initial_object_pose(scenario: Scenario) -> RigidTransform:
    return object_pose(scenario, scenario.object.initial_xy, scenario.object.initial_theta)


def set_brakes(plant: MultibodyPlant, plant_context, handles: HandHandles, engaged) -> None:
    """Locks (engaged = 1) or unlocks each finger joint: the electrostatic brakes.

    Joint locks live in the plant context and cannot be changed from inside a Diagram
    (drake#20571): the station's runner calls this between AdvanceTo steps (see brakes.py).
    """
    for joint, on in zip(handles.joints, engaged):
        if on and not joint.is_locked(plant_context):
            joint.Lock(plant_context)
        elif not on and joint.is_locked(plant_context):
            joint.Unlock(plant_context)
