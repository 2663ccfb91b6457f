"""The contract every domain environment fulfils so the learner can drive it.

A domain is a ``gymnasium.Env`` whose observation *is* the feature vector the policy and
the query selectors see (HOG for driving, the flattened pose for needle insertion, object
poses and joint angles for grasping). On top of the Gymnasium API it offers the two
oracles of the paper (Sec. III): the supervisor, who labels a state with a control, and the
demonstrator who provides the initial demonstrations D0; plus snapshots so that states
visited during a roll-out can be labelled afterwards, and the task's cost.

The *trial* (a track, a nominal start pose, a clutter layout) is fixed at construction by
``trial_seed``; ``reset(seed=...)`` draws the per-episode randomness (start noise, target
pose) from ``self.np_random``; ``reset(seed=..., options={"evaluation": True})`` starts an
evaluation episode (:mod:`shiv.evaluation`), which may draw its start from a wider
distribution covering the task (the driving domain: anywhere along the lap).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np

ControlType = Literal["discrete", "continuous"]


class ShivEnv(gym.Env):
    """Base class of the domain environments (see module docstring)."""

    control_type: ClassVar[ControlType] = "continuous"
    #: What :meth:`episode_cost` counts, for people reading a log ("crashes", "cm", ...).
    cost_unit: ClassVar[str] = "cost"

    def expert_action(self) -> Any:
        """The supervisor's control at the current state: one query to the oracle."""
        raise NotImplementedError

    def demo_action(self) -> Any:
        """The demonstrator's control at the current state, used to build D0."""
        return self.expert_action()

    def get_state(self) -> Any:
        """A picklable snapshot from which :meth:`set_state` restores the simulation."""
        raise NotImplementedError

    def set_state(self, state: Any) -> None:
        """Restore a snapshot taken with :meth:`get_state`."""
        raise NotImplementedError

    def episode_cost(self) -> float:
        """The task cost of the episode so far (paper Sec. VI-A: crashes, distance, ...)."""
        raise NotImplementedError

    def episode_measures(self) -> dict[str, float]:
        """Numbers about the episode so far besides its cost (e.g. grasping's success), one
        per name; an evaluation reports each one's mean over its episodes. None by default."""
        return {}

    def lockstep_episodes(
        self,
        act: Callable[[np.ndarray], Any],
        horizon: int,
        seeds: Sequence[int],
        options: dict[str, Any] | None = None,
    ) -> list[tuple[float, dict[str, float]]] | None:
        """Optional, for speed: the episodes of :func:`shiv.rollout.run_episodes` (each
        episode's cost and :meth:`episode_measures`, one per seed), run side by side.

        An env whose step can move several episodes at once (the needle: one stacked SE(3)
        step) returns the outcomes the one-by-one episodes give, value for value; ``act`` is
        then a function of the observation alone (a policy's controller, never one that
        reads the env). None (the default): not offered, the episodes run one by one.
        """
        return None

    def save_rollout_pictures(self, states: Sequence[Any], out_dir: Path) -> list[Path]:
        """Draw PNGs of a roll-out given its snapshots; returns the files written."""
        return []

    @property
    def feature_dim(self) -> int:
        """Length of the feature vector (the observation)."""
        return int(np.prod(self.observation_space.shape))

    @property
    def feature_weights(self) -> np.ndarray | None:
        """How many features of the represented state each observed value stands for.

        None (the default) means one each. An observation that stores repeated features
        once, scaled by sqrt(count) so that inner products are exact (the driving domain's
        compact HOG), returns the counts; per-dimension standardisation needs them
        (:class:`shiv.kernels.KernelEngine`).
        """
        return None
