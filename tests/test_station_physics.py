"""Physics sanity of the simulated station: tendon, springs, limits, brakes, object on table."""

from __future__ import annotations

import numpy as np
import pytest

FAR = "object: {initial_xy: [0.0, 0.25]}"  # out of the fingers' reach


@pytest.fixture
def far_scenario(scenario):
    scenario.object.initial_xy = [0.0, 0.25]
    return scenario


def test_pulling_with_one_joint_free_flexes_only_that_joint(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(motor=[0.8, 0.8], brakes=[1, 0, 1, 1, 1, 0])  # left j1 and right j2 free
    h.advance(2.5)  # 0.8 rad at the 0.5 rad/s profile velocity, then settle
    q = h.q()
    r = far_scenario.tendon.moment_arms
    rs = far_scenario.tendon.spool_radius
    assert q[1] == pytest.approx(0.8 * rs / r[1], abs=0.03)
    assert q[5] == pytest.approx(0.8 * rs / r[2], abs=0.03)
    for i in (0, 2, 3, 4):
        assert abs(q[i]) < 1e-6


def test_releasing_the_tendon_lets_the_springs_extend_the_finger(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(motor=[1.5, 1.5], brakes=[0, 0, 0, 0, 0, 0])
    h.advance(3.5)
    assert h.q().sum() > 1.5  # flexed, shared among the joints
    h.command(motor=[0.0, 0.0])
    h.advance(4.0)
    np.testing.assert_allclose(h.q(), 0.0, atol=0.02)


def test_joint_limits_hold(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(motor=[6.0, 6.0], brakes=[1, 1, 0, 1, 1, 0])  # asks for far beyond 90 degrees
    h.advance(4.0)
    q = h.q()
    assert np.all(q <= np.pi / 2 + 0.01)
    assert q[2] > np.pi / 2 - 0.05


def test_engaged_brake_holds_its_joint_under_tendon_load(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(motor=[0.6, 0.6], brakes=[0, 1, 1, 0, 1, 1])
    h.advance(2.0)
    held = h.q().copy()
    assert np.all(held[[0, 3]] > 0.5)
    # Engage every brake and pull hard: the tendon is loaded to the current limit, nothing moves.
    h.command(motor=[3.0, 3.0], brakes=[1, 1, 1, 1, 1, 1])
    h.advance(2.0)
    np.testing.assert_allclose(h.q(), held, atol=1e-6)
    motor = h.out("hand.motor_position_measured")
    assert np.all(motor < 1.0)  # the servos stall against the locked finger


def test_profile_velocity_limits_the_motor_speed(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(motor=[2.0, 0.0], brakes=[0, 0, 0, 1, 1, 1])
    h.advance(1.0)
    v = far_scenario.servo.profile_velocity
    assert h.out("hand.motor_position_measured")[0] == pytest.approx(v * 1.0, abs=0.08)


def test_object_rests_when_untouched_and_slides_when_pushed(scenario, harness_factory):
    h = harness_factory(scenario)
    start = h.out("sim.object_pose")
    h.advance(1.0)
    np.testing.assert_allclose(h.out("sim.object_pose")[:2], start[:2], atol=1e-4)
    # Sweep the left finger into the object with its proximal joint.
    h.command(motor=[1.6, 0.0], brakes=[0, 1, 1, 1, 1, 1])
    h.advance(3.5)
    moved = np.linalg.norm(h.out("sim.object_pose")[:2] - start[:2])
    assert moved > 0.005


def test_brake_changes_are_applied_between_steps(far_scenario, harness_factory):
    h = harness_factory(far_scenario)
    h.command(brakes=[0, 1, 0, 1, 0, 1])
    h.advance(0.05)
    locked = [j.is_locked(h.sim.plant_context()) for j in h.sim.joints]
    assert locked == [False, True, False, True, False, True]


def test_goal_current_factor_sets_the_spools_stall_torque(far_scenario, harness_factory):
    """With servo.current_boost_max = 2 the spools stall against locked fingers at
    factor * current_limit * torque_constant (N m): 1 unconnected, then 2, 1.5, and a factor
    above the maximum clipped to it."""
    far_scenario.servo.current_boost_max = 2.0
    h = harness_factory(far_scenario)
    servo = far_scenario.servo
    nominal = servo.current_limit * servo.torque_constant
    plant = h.sim.plant
    h.command(motor=[3.0, 3.0], brakes=[1] * 6)
    port = h.station.GetInputPort("hand.motor_current_factor")
    for factor, expected in ((None, 1.0), (2.0, 2.0), (1.5, 1.5), (7.0, 2.0)):
        if factor is not None:
            port.FixValue(h.sim.station_context(), [factor, factor])
        h.advance(1.5)
        torque = plant.get_net_actuation_output_port().Eval(h.sim.plant_context())
        np.testing.assert_allclose(torque, expected * nominal, rtol=2e-3)  # the two spools


@pytest.mark.parametrize("amps", [0.3, 0.6])
def test_emulated_servo_goal_current_reaches_the_simulated_spools(far_scenario, amps):
    """The emulated hardware's physics passes the servos' current (min of Current Limit and
    Goal Current) to the station: spools stalled against locked fingers at amps * Kt."""
    from drake_hand.emulation.servo_emulator import ServoPhysicsInput
    from drake_hand.emulation.sim_physics import SimulatedHandPhysics

    far_scenario.servo.current_boost_max = 2.0
    physics = SimulatedHandPhysics(far_scenario)
    physics.board_physics(0.0, np.ones(6))  # every brake engaged
    inputs = [ServoPhysicsInput(dxl_id=i, goal_position=3.0, present_position=0.0,
                                torque_enabled=True, operating_mode=5, current_limit=amps,
                                position_p_gain=800, max_velocity=10.0, dt=0.005)
              for i in (1, 2)]
    physics.servo_physics(inputs)
    for _ in range(15):
        physics.step(0.1)
    torque = physics.plant.get_net_actuation_output_port().Eval(physics.sim.plant_context())
    np.testing.assert_allclose(torque, amps * far_scenario.servo.torque_constant, rtol=2e-3)
