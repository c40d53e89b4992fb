"""Seed sets: tuning seeds for choosing anything, evaluation seeds only for reported results.

A trial's seed `k` derives every random stream of that trial (`seed_streams`): the simulated
ToF noise and glitches, the particle filter, the controller's sampling, and the draw of the
simulated world's ranges (scenario `world:`). Seeds 0-999 are for tuning (choosing a parameter,
a rule, a default); seeds from 10000 on are for evaluation and are never used to choose.
"""

from __future__ import annotations

import dataclasses as dc
import re

TUNING = range(0, 1000)
EVALUATION_START = 10000

# Offsets of the ToF and controller streams from the trial seed (the estimator uses the seed
# itself); kept as before the seed sets existed, so a tuning seed's trial is unchanged.
TOF_OFFSET = 1000
CONTROLLER_OFFSET = 2000
# The ToF stream of `drake-hand calibrate --seed k`'s simulated sweep (not part of a trial).
CALIBRATION_TOF_OFFSET = 3000
from drake_hand.station.world import WORLD_STREAM  # the world draw: default_rng([seed, WORLD_STREAM])


class SeedError(ValueError):
    """A `--seeds` value that is not tuning, evaluation, A:B or A,B,...."""


@dc.dataclass(frozen=True)
class SeedSet:
    name: str  # "tuning", "evaluation" or "custom" (A:B across both or outside them)
    seeds: tuple[int, ...]

    def describe(self) -> str:
        s = self.seeds
        if len(s) > 1 and s != tuple(range(s[0], s[0] + len(s))):
            span = ",".join(map(str, s))
        else:
            span = f"{s[0]}..{s[-1]}" if len(s) > 1 else (str(s[0]) if s else "none")
        return f"{self.name} seeds {span} ({len(s)})"


def classify(seeds) -> str:
    """The set a list of seeds belongs to: tuning, evaluation or custom (mixed/outside)."""
    seeds = list(seeds)
    if seeds and all(s in TUNING for s in seeds):
        return "tuning"
    if seeds and all(s >= EVALUATION_START for s in seeds):
        return "evaluation"
    return "custom"


def parse_seeds(spec: str, trials: int) -> SeedSet:
    """`tuning` (0, 1, ...), `evaluation` (10000, 10001, ...): the first `trials` of the set;
    `A:B`: seeds A..B-1; `A,B,...`: those seeds (then `trials` is ignored). Raises SeedError
    naming the value."""
    spec = spec.strip()
    if trials < 1 and spec in ("tuning", "evaluation"):
        raise SeedError(f"--trials must be >= 1, got {trials}")
    if spec == "tuning":
        if trials > len(TUNING):
            raise SeedError(f"--trials {trials}: the tuning set has only {len(TUNING)} seeds")
        return SeedSet("tuning", tuple(range(trials)))
    if spec == "evaluation":
        return SeedSet("evaluation", tuple(range(EVALUATION_START, EVALUATION_START + trials)))
    if re.fullmatch(r"\d+(,\d+)+", spec):
        seeds = tuple(int(x) for x in spec.split(","))
        if len(set(seeds)) != len(seeds):
            raise SeedError(f"--seeds {spec!r} names a seed twice")
        return SeedSet(classify(seeds), seeds)
    m = re.fullmatch(r"(\d+):(\d+)", spec)
    if not m or int(m[1]) >= int(m[2]):
        raise SeedError(f"--seeds must be tuning, evaluation, A:B with A < B or A,B,..., "
                        f"got {spec!r}")
    seeds = tuple(range(int(m[1]), int(m[2])))
    return SeedSet(classify(seeds), seeds)


def seed_streams(seed: int) -> dict:
    """Every seed a trial with seed `seed` uses, by stream (recorded in its result file)."""
    return {"trial": int(seed), "tof": TOF_OFFSET + int(seed), "estimator": int(seed),
            "controller": CONTROLLER_OFFSET + int(seed), "world": [int(seed), WORLD_STREAM]}
