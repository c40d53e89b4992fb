"""Shared fixtures: scenarios and a small station harness."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_hand.scenario import load_scenario
from drake_hand.station.brakes import StationSimulator
from drake_hand.station.station import MakeHandStation, add_constant_commands


@pytest.fixture
def scenario():
    """The default scenario with the ToF noise and glitches off (deterministic geometry), its
    rollouts in the test's own process (helper processes give identical results:
    tests/test_rollout.py; starting one per controller would only slow the suite)."""
    s = load_scenario()
    s.tof.noise_std_mm = 0.0
    s.tof.glitch_probability = 0.0
    s.controller.rollout_processes = 1
    return s


@pytest.fixture
def noise_filter():
    """A factory for the motion-noise options' tests: (field, value) -> (a 300-particle filter
    of the default scenario with `estimator.<field>` = value, its initial state with the preset
    grasp as the last joint reading, the preset grasp (6, rad))."""
    from drake_hand.estimation.particle_filter import ParticleFilterEstimator
    from drake_hand.hand.grasp import preset_grasp

    def make(field, value):
        s = load_scenario()
        setattr(s.estimator, field, value)
        s.estimator.num_particles = 300
        est = ParticleFilterEstimator(s)
        q = preset_grasp(s)
        return est, dc.replace(est.initial_state(), q_prev=q.copy()), q
    return make


@pytest.fixture
def assert_paper_motion(noise_filter):
    """(field, value) -> asserts that a filter with `estimator.<field>` = value moves the
    particles exactly as a filter whose field was never set (the paper's), to the bit."""
    from drake_hand.estimation.particle_filter import ParticleFilterEstimator

    def check(field, value):
        est, state, q = noise_filter(field, value)
        s = load_scenario()
        s.estimator.num_particles = 300
        paper = ParticleFilterEstimator(s)
        zero = np.zeros(3)
        np.testing.assert_array_equal(
            est.predict(state, q, np.random.default_rng(4), displacement=zero)[0],
            paper.predict(state, q, np.random.default_rng(4), displacement=zero)[0])
    return check


def _still_updates(est, state, q, updates=100):
    for k in range(updates):
        state = dc.replace(state, particles=est.predict(
            state, q, np.random.default_rng(k), displacement=np.zeros(3))[0])
    return state


@pytest.fixture
def still_updates():
    """(est, state, q, updates=100) -> `state` after that many motion updates of `est` with the
    hand still at q and no expected displacement (update k draws its noise from
    default_rng(k))."""
    return _still_updates


@pytest.fixture
def still_spread(noise_filter):
    """(field, value) -> the x spread (m) of the particles' moves over 100 motion updates with
    the hand still and no expected displacement."""
    def spread(field, value, updates=100):
        est, state, q = noise_filter(field, value)
        moved = _still_updates(est, state, q, updates)
        return float(np.std(moved.particles[:, 0] - state.particles[:, 0]))
    return spread


class StationHarness:
    """A station with constant-value sources on its inputs that tests can change."""

    def __init__(self, scenario, meshcat=None):
        b = DiagramBuilder()
        self.station = b.AddSystem(MakeHandStation(scenario, meshcat=meshcat))
        self.motor, self.brake = add_constant_commands(b, self.station)
        self.diagram = b.Build()
        self.sim = StationSimulator(self.diagram, scenario)
        self.sim.initialize()

    def command(self, motor=None, brakes=None):
        ctx = self.sim.context
        if motor is not None:
            self.motor.get_mutable_source_value(
                self.motor.GetMyMutableContextFromRoot(ctx)).SetFromVector(motor)
        if brakes is not None:
            self.brake.get_mutable_source_value(
                self.brake.GetMyMutableContextFromRoot(ctx)).SetFromVector(brakes)

    def advance(self, dt):
        self.sim.advance_to(self.sim.context.get_time() + dt)

    def out(self, name):
        return np.array(self.station.GetOutputPort(name).Eval(self.sim.station_context()))

    def q(self):
        """True finger joint angles (rad) from the plant."""
        from drake_hand.hand.plant import JOINT_NAMES

        pc = self.sim.plant_context()
        return np.array([self.sim.plant.GetJointByName(n).get_angle(pc) for n in JOINT_NAMES])


@pytest.fixture
def harness_factory():
    return StationHarness
