"""Seeds derived from a run's ``seed``, one stream per purpose.

Every stochastic piece of a run gets its own seed from ``(seed, purpose, index)`` through
``numpy.random.SeedSequence``, so the roll-out of iteration k sees the same start state
whichever method is run, and adding a new consumer never shifts the others' streams.
"""

from __future__ import annotations

import zlib

import numpy as np


def derive_seed(seed: int, purpose: str, index: int = 0) -> int:
    """A 32-bit seed for ``purpose`` (e.g. ``"rollout"``) number ``index`` of run ``seed``."""
    tag = zlib.crc32(purpose.encode())
    return int(np.random.SeedSequence([seed, tag, index]).generate_state(1)[0])


def derive_rng(seed: int, purpose: str, index: int = 0) -> np.random.Generator:
    """A ``numpy.random.Generator`` on the stream :func:`derive_seed` names."""
    return np.random.default_rng(derive_seed(seed, purpose, index))
