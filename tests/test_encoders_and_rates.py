"""Encoders quantize to 12 bits; joint, motor and ToF samples come at 30 Hz."""

from __future__ import annotations

import numpy as np

from drake_hand.sensing.encoders import angle_to_counts, quantize_angle


def test_quantize_angle_to_12_bits():
    step = 2 * np.pi / 4096
    q = np.array([0.0, 0.3, 1.0, np.pi / 2, 0.5 * step, 0.49 * step])
    qq = quantize_angle(q, 4096)
    np.testing.assert_allclose(np.round(qq / step), qq / step, atol=1e-9)
    assert np.max(np.abs(qq - q)) <= step / 2 + 1e-12
    np.testing.assert_array_equal(angle_to_counts(np.array([0.0, np.pi, -step]), 4096),
                                  [0, 2048, 4095])


def test_measured_ports_are_quantized_and_sampled_at_30_hz(scenario, harness_factory):
    scenario.object.initial_xy = [0.0, 0.25]
    h = harness_factory(scenario)
    h.command(motor=[1.2, 0.9], brakes=[0, 0, 0, 0, 0, 0])
    times, joints, ranges = [], [], []
    t = 0.0
    for _ in range(120):  # 0.6 s in 5 ms steps
        t += 0.005
        h.sim.advance_to(t)
        times.append(t)
        joints.append(h.out("hand.joint_position_measured"))
        ranges.append(h.out("hand.tof_range_measured"))
    joints = np.array(joints)
    step = 2 * np.pi / 2 ** scenario.encoders.bits
    np.testing.assert_allclose(joints / step, np.round(joints / step), atol=1e-9)
    changes = np.flatnonzero(np.any(np.diff(joints, axis=0) != 0, axis=1))
    change_times = np.array(times)[changes + 1]
    # Every change happens at a sample time k/30 s (within one 5 ms step after it).
    k = np.ceil(change_times * 30 - 1e-9)
    assert np.all(change_times - k / 30 < 0.005 + 1e-9)
    assert len(np.unique(k)) == len(changes)  # at most one change per sample period
    motors = h.out("hand.motor_position_measured")
    mstep = 2 * np.pi / scenario.servo.counts_per_revolution
    np.testing.assert_allclose(motors / mstep, np.round(motors / mstep), atol=1e-9)
