"""Evaluation episodes without a roll-out's record: the same costs and measures as ``rollout``."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.kernel_ridge import KernelRidge

import shiv.evaluation as evaluation_module
import shiv.learner as learner_module
from shiv import collect_demonstrations
from shiv.domains.driving import DrivingEnv
from shiv.domains.grasping import GraspingEnv
from shiv.domains.needle import NeedleEnv
from shiv.evaluation import EVALUATION_OPTIONS, evaluation_seeds
from shiv.learner import OnlineLearner
from shiv.rollout import policy_controller, rollout, run_episodes
from shiv.selectors import AskAlways


class _NoSnapshots:
    """An env whose snapshots must not be taken."""

    def __init__(self, env):
        self.env = env

    def __getattr__(self, name):
        if name == "get_state":
            raise AssertionError("an evaluation episode took a snapshot")
        return getattr(self.env, name)


@pytest.mark.parametrize(
    ("make", "act", "horizon"),
    [
        (lambda: DrivingEnv(trial_seed=5000), lambda env: lambda obs: int(obs[7] * 10) % 3, 60),
        (
            lambda: GraspingEnv(trial_seed=5000),
            lambda env: lambda obs: np.array([0.2, 0.9, float(obs[1] > 3.0)]),
            80,
        ),
        (lambda: GraspingEnv(trial_seed=5001), lambda env: lambda obs: env.demo_action(), 200),
    ],
)
def test_run_episodes_gives_the_rollouts_costs_and_measures(make, act, horizon):
    env, reference = make(), make()
    seeds = evaluation_seeds(5000, 3)
    got = run_episodes(_NoSnapshots(env), act(env), horizon, seeds, EVALUATION_OPTIONS)
    expected = []
    for seed in seeds:
        cost = rollout(reference, act(reference), horizon, seed, EVALUATION_OPTIONS).cost
        expected.append((cost, reference.episode_measures()))
    assert got == expected


def test_the_learner_builds_one_controller_per_fitted_policy(monkeypatch):
    """The roll-out and the evaluation episodes of an iteration share its controller."""
    built = []

    def counting(policy):
        built.append(policy)
        return policy_controller(policy)

    for module in (learner_module, evaluation_module):
        monkeypatch.setattr(module, "policy_controller", counting)
    env = NeedleEnv(trial_seed=5000, horizon=20)
    X0, U0 = collect_demonstrations(env, 1, 20, 5000)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        AskAlways(),
        iterations=2,
        horizon=20,
        seed=5000,
        progress=False,
        eval_episodes=3,
    )
    learner.learn(X0, U0)
    assert len(built) == 3 and len({id(p) for p in built}) == 3
