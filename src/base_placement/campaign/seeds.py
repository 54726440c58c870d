"""Seeds of a campaign's trials, derived from the campaign's seed and the trial's identity alone.

A trial's seed depends on (campaign seed, scenario, cell or scene, trial index) and not on the
approach: every approach meets the same scene, start pose, sensor noise, localisation errors and
injected faults, so the comparison between approaches is paired. It does not depend on the
number of workers, the engine or the order in which trials run either.
"""

from __future__ import annotations

import zlib

import numpy as np


def derive_seed(seed: int, *parts: int | str) -> int:
    """A 31-bit seed from ``seed`` and ``parts`` (integers, or strings hashed with CRC-32),
    through NumPy's SeedSequence (well mixed: neighbouring inputs give unrelated seeds)."""
    entropy = [int(seed)] + [zlib.crc32(p.encode()) if isinstance(p, str) else int(p) for p in parts]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] >> 1)


def trial_seed(seed: int, scenario: str, unit: str, trial: int) -> int:
    """The seed of trial ``trial`` of ``unit`` (a cell "x,y" or a scene "scene-N") in ``scenario``."""
    return derive_seed(seed, scenario, unit, trial)
