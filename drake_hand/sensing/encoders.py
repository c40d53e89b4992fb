"""Sampled, quantized position sensors: the AEAT-8800 joint encoders and the servos' encoders."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_hand.hand.plant import JOINT_NAMES


def quantize_angle(q: np.ndarray, counts_per_revolution: int) -> np.ndarray:
    """Rounds angles (rad) to the nearest encoder count (2*pi / counts_per_revolution)."""
    step = 2 * np.pi / counts_per_revolution
    return np.round(np.asarray(q) / step) * step


def angle_to_counts(q: np.ndarray, counts_per_revolution: int) -> np.ndarray:
    """Absolute counts in [0, counts_per_revolution) of angles (rad)."""
    counts = np.round(np.asarray(q) * counts_per_revolution / (2 * np.pi)).astype(np.int64)
    return np.mod(counts, counts_per_revolution)


def joint_encoder_offsets(encoders) -> np.ndarray:
    """The joint encoders' zero errors (6,) [rad, JOINT_NAMES order] of an `EncoderConfig`
    (`offset_deg`; zeros when none): what each encoder reads beyond its joint's true angle."""
    if not encoders.offset_deg:
        return np.zeros(len(JOINT_NAMES))
    return np.deg2rad(np.asarray(encoders.offset_deg, float))


class QuantizedPositionSampler(LeafSystem):
    """Samples selected entries of a plant state vector at `rate_hz` and quantizes them.

    Input `state` (the plant's [q; v]); output `position_measured` (len(indices), rad), held
    between samples (a zero-order hold in discrete state, as the real 30 Hz sensors are).
    `offset` (len(indices), rad; default zeros) is added to each sampled angle before it is
    quantized: an encoder whose zero is off by that much.
    """

    def __init__(self, num_states: int, indices, counts_per_revolution: int, rate_hz: float,
                 initial=None, offset=None):
        super().__init__()
        self._indices = np.asarray(indices, dtype=int)
        self._cpr = int(counts_per_revolution)
        n = len(self._indices)
        self._offset = np.zeros(n) if offset is None else np.asarray(offset, float)
        self.DeclareVectorInputPort("state", num_states)
        init = np.zeros(n) if initial is None else np.asarray(initial, float)
        state = self.DeclareDiscreteState(BasicVector(quantize_angle(init, self._cpr)))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate_hz, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)
        self.DeclareStateOutputPort("position_measured", state)

    def _sample(self, context, discrete_state):
        x = self.get_input_port(0).Eval(context)
        discrete_state.get_mutable_vector(0).SetFromVector(
            quantize_angle(x[self._indices] + self._offset, self._cpr))
        return EventStatus.Succeeded()
