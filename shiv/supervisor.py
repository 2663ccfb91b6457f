"""The supervisor as an oracle that counts its queries (the burden SHIV reduces)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from shiv.domains.base import ShivEnv


class Supervisor:
    """Labels snapshots of ``env`` with ``env.expert_action()``; every label is one query."""

    def __init__(self, env: ShivEnv) -> None:
        self.env = env
        self.queries = 0

    def label(self, snapshots: Sequence[Any]) -> list[Any]:
        """The supervisor's control at each snapshot (paper Sec. V-B: u~ = pi~(x) + eps)."""
        labels = []
        for snapshot in snapshots:
            self.env.set_state(snapshot)
            labels.append(self.env.expert_action())
        self.queries += len(labels)
        return labels


def stack_controls(controls: Sequence[Any]) -> np.ndarray:
    """Controls as an array: (n,) ints for discrete domains, (n, k) floats for continuous."""
    arr = np.asarray([np.asarray(c) for c in controls])
    return arr.astype(np.int64) if np.issubdtype(arr.dtype, np.integer) else arr.astype(float)
