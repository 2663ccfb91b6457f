"""The supervisor as an oracle that counts its queries (the burden SHIV reduces).

:class:`Supervisor` is the scripted one (``supervisor=scripted``, the default): it labels a
snapshot with ``env.expert_action()``. ``supervisor=human`` puts a person in its place
(:mod:`shiv.human`); :func:`build_oracles` gives a run the ones its config names. Every
supervisor answers ``label(snapshots, request)`` with one control per snapshot (None where a
person skipped the state), counts the labels it gave in ``queries`` and reports in
``last_seconds`` a person's time on the last call: their seconds in the window, and 0 for
the scripted supervisor, whose labels cost nobody's time (its compute time is the learner's
``supervisor`` phase, ``time_supervisor_s`` in results.csv).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shiv.domains.base import ShivEnv


@dataclass(frozen=True)
class LabelRequest:
    """Where the snapshots to label come from: iteration ``iteration``'s roll-out
    ``trajectory``, steps ``indices`` (in roll-out order); ``trajectory.controls[i]`` is the
    policy's own control at step i (beta = 0)."""

    iteration: int
    indices: np.ndarray
    trajectory: Any


class Supervisor:
    """Labels snapshots of ``env`` with ``env.expert_action()``; every label is one query."""

    kind = "program"

    def __init__(self, env: ShivEnv) -> None:
        self.env = env
        self.queries = 0
        self.last_seconds = 0.0

    def label(self, snapshots: Sequence[Any], request: LabelRequest | None = None) -> list[Any]:
        """The supervisor's control at each snapshot (paper Sec. V-B: u~ = pi~(x) + eps)."""
        labels = []
        for snapshot in snapshots:
            self.env.set_state(snapshot)
            labels.append(self.env.expert_action())
        self.queries += len(labels)
        return labels

    def close(self) -> None:
        """Nothing to release (a person's supervisor closes its window)."""


def stack_controls(controls: Sequence[Any]) -> np.ndarray:
    """Controls as an array: (n,) ints for discrete domains, (n, k) floats for continuous."""
    arr = np.asarray([np.asarray(c) for c in controls])
    return arr.astype(np.int64) if np.issubdtype(arr.dtype, np.integer) else arr.astype(float)


def build_oracles(
    cfg: Any, env: ShivEnv, run_dir: str | Path, config_hash: str = "", person: Any = None
) -> tuple[Any, Any]:
    """The run's supervisor and its human demonstrator (None: the env's ``demo_action``).

    ``person`` stands in for the person at the keys (tests: a
    :class:`shiv.human.person.ScriptedPerson`); without it ``supervisor.person=scripted``
    makes one.
    """
    settings = cfg.get("supervisor") or {"name": "scripted"}
    human_supervisor = settings.get("name", "scripted") == "human"
    human_demonstrator = cfg.get("demonstrator", "scripted") == "human"
    if not (human_supervisor or human_demonstrator):
        return Supervisor(env), None
    from shiv.config import ConfigError
    from shiv.human import availability_problem

    if (problem := availability_problem()) is not None:
        raise ConfigError(problem)
    from shiv.human.supervisor import human_oracles

    supervisor, demonstrator = human_oracles(
        env,
        run_dir,
        settings,
        supervisor=human_supervisor,
        demonstrator=human_demonstrator,
        config_hash=config_hash,
        person=person,
    )
    return supervisor or Supervisor(env), demonstrator
