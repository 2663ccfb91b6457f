"""A domain of your own, in 50 lines: a point in the plane steered to a goal.

The smallest example of the :class:`shiv.domains.base.ShivEnv` contract (a Gymnasium
environment plus ``expert_action``, ``demo_action``, ``get_state``/``set_state`` and
``episode_cost``); the README's and docs/library.md's examples run DAgger and SHIV on it, and
the learner tests and the behaviour test (tests/library/test_point_reach_behaviour.py) use it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from shiv.domains.base import ShivEnv


class PointReachEnv(ShivEnv):
    """x in R^2, u in [-1, 1]^2, x <- x + 0.1 u; the expert heads straight for the goal."""

    control_type = "continuous"

    def __init__(self, trial_seed: int = 0, start_noise: float = 0.3) -> None:
        self.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self.goal = np.array([1.0, 1.0])
        self.start = np.random.default_rng(trial_seed).normal(-1.0, 0.1, size=2)
        self.start_noise = start_noise
        self.x = self.start.copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.x = self.start + self.np_random.normal(0.0, self.start_noise, size=2)
        return self.x.copy(), {}

    def step(self, action: Any):
        u = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        self.x = np.clip(self.x + 0.1 * u, -10.0, 10.0)
        return self.x.copy(), -self.episode_cost(), False, False, {}

    def expert_action(self) -> np.ndarray:
        direction = self.goal - self.x
        return np.clip(direction / max(np.linalg.norm(direction), 0.1), -1.0, 1.0)

    def demo_action(self) -> np.ndarray:
        return np.clip(self.expert_action() + self.np_random.normal(0.0, 0.2, size=2), -1, 1)

    def get_state(self) -> np.ndarray:
        return self.x.copy()

    def set_state(self, state: np.ndarray) -> None:
        self.x = np.array(state, dtype=float)

    def episode_cost(self) -> float:
        return float(np.linalg.norm(self.goal - self.x))
