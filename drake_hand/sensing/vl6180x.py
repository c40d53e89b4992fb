"""The VL6180X time-of-flight module's reading model (pure numpy; ranges in mm).

From a true beam distance d (mm, from the module; inf = nothing hit) to a reported reading:
- no target (d = inf, or d beyond `no_target_beyond_mm`): 255, status 7 (no convergence);
- Gaussian noise of `noise_std_mm` on targets in range;
- below `min_range_mm` (10 mm, the module's minimum sensing distance) the module cannot resolve
  the distance: it reports `min_range_mm`, status 14 (range underflow). The fingertip's PDMS
  keeps targets at >= 15 mm unless the cover is pressed in;
- with probability `glitch_probability` a reading is replaced by a uniform random value in
  [0, 255] (status 0: a glitch looks like a valid reading);
- readings are integers in 0..255 (the 8-bit result register);
- tactile mode (the paper's baseline): every reading above `d_tact_max_mm` becomes `d_tact_max_mm`.
"""

from __future__ import annotations

import numpy as np

NO_TARGET = 255.0
STATUS_OK = 0
STATUS_NO_TARGET = 7
STATUS_UNDERFLOW = 14


def tactile_truncate(z, d_tact_max_mm: float = 18.0) -> np.ndarray:
    """The paper's tactile baseline (Sec. IV-A): readings above d_tact_max (mm) are reported as
    d_tact_max. The estimator applies it to measured and expected readings alike; NaN stays NaN.
    """
    return np.minimum(np.asarray(z, dtype=float), d_tact_max_mm)


def readings_from_distances(d_mm: np.ndarray, rng: np.random.Generator, *, noise_std_mm: float,
                            glitch_probability: float, min_range_mm: float,
                            max_range_mm: float, no_target_beyond_mm: float,
                            mode: str = "proximity", d_tact_max_mm: float = 18.0):
    """Returns (readings mm (float, integer-valued), status codes) for true distances `d_mm`."""
    d = np.asarray(d_mm, dtype=float)
    status = np.full(d.shape, STATUS_OK, dtype=np.int64)
    noisy = d + rng.normal(0.0, noise_std_mm, d.shape) if noise_std_mm > 0 else d.copy()
    no_target = ~np.isfinite(d) | (d > min(no_target_beyond_mm, max_range_mm))
    under = ~no_target & (noisy < min_range_mm)
    z = np.clip(np.round(noisy), min_range_mm, max_range_mm)
    z = np.where(no_target, NO_TARGET, z)
    status[no_target] = STATUS_NO_TARGET
    status[under] = STATUS_UNDERFLOW
    if glitch_probability > 0:
        glitch = rng.random(d.shape) < glitch_probability
        z = np.where(glitch, np.round(rng.uniform(0.0, NO_TARGET, d.shape)), z)
        status[glitch] = STATUS_OK
    if mode == "tactile":
        z = tactile_truncate(z, d_tact_max_mm)
    return z, status
