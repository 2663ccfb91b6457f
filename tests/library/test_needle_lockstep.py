"""The needle's evaluation episodes in lockstep give the one-by-one episodes' bits."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from sklearn.kernel_ridge import KernelRidge

from shiv import collect_demonstrations
from shiv.domains.needle import NeedleEnv, se3
from shiv.evaluation import EVALUATION_OPTIONS, evaluate, evaluation_seeds
from shiv.rollout import is_policy_controller, policy_controller, run_episodes

N = 10_000


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _twists(rng: np.random.Generator) -> np.ndarray:
    """Twists of every size a step sees and beyond: needle controls with noise, large
    motions, rotations below the Taylor branch (1e-2) and at zero."""
    q = N // 4
    xi = np.concatenate(
        [
            rng.normal(scale=0.05, size=(q, 6)),
            rng.normal(scale=1.0, size=(q, 6)),
            rng.normal(scale=3e-3, size=(q, 6)),
            rng.normal(scale=1e-6, size=(N - 3 * q, 6)),
        ]
    )
    xi[:10, 3:] = 0.0
    return xi


def test_stacked_exp_gives_the_bits_of_exp_on_10000_twists():
    xi = _twists(np.random.default_rng(5000))
    expected = np.stack([se3.exp(x) for x in xi])
    np.testing.assert_array_equal(_bits(se3.exp_batch(xi)), _bits(expected))
    np.testing.assert_array_equal(
        _bits(se3.norms(xi[:, 3:])), _bits([np.linalg.norm(x[3:]) for x in xi])
    )


def test_a_stacked_step_gives_the_bits_of_a_step_on_10000_poses():
    """P <- project(P exp(xi)) for poses along needle paths and for arbitrary ones."""
    rng = np.random.default_rng(5001)
    xi = _twists(rng)
    poses = np.stack([se3.project(se3.exp(rng.normal(scale=2.0, size=6))) for _ in range(N)])
    expected = np.stack([se3.project(p @ se3.exp(x)) for p, x in zip(poses, xi, strict=True)])
    got = se3.project_batch(np.matmul(poses, se3.exp_batch(xi)))
    np.testing.assert_array_equal(_bits(got), _bits(expected))


def test_stacked_projection_of_arbitrary_blocks_reflections_included():
    """Blocks far from rotations, half of them with a negative determinant (the sign flip)."""
    rng = np.random.default_rng(5002)
    blocks = rng.normal(size=(2000, 4, 4))
    blocks[:1000, :3, 0] *= -1.0
    expected = np.stack([se3.project(b) for b in blocks])
    got = se3.project_batch(blocks)
    u, _, vt = np.linalg.svd(blocks[:, :3, :3])
    assert (np.linalg.det(u @ vt) < 0).sum() > 500
    np.testing.assert_array_equal(_bits(got), _bits(expected))
    assert np.allclose(np.linalg.det(got[:, :3, :3]), 1.0)


@pytest.fixture(scope="module")
def policy():
    env = NeedleEnv(trial_seed=5003)
    X, U = collect_demonstrations(env, 2, 60, 5003)
    return KernelRidge(kernel="rbf").fit(X, U)


@pytest.mark.parametrize(
    ("settings", "horizon"),
    [
        ({}, 120),  # the paper's episodes
        ({"horizon": 50}, 120),  # the env truncates first
        ({}, 30),  # the caller's horizon ends them first
        ({"workspace_radius": 3.2}, 120),  # some terminate early, at different steps
    ],
)
def test_lockstep_episodes_give_the_one_by_one_outcomes_and_final_state(policy, settings, horizon):
    act = policy_controller(policy)
    seeds = evaluation_seeds(5004, 6)
    one_by_one, lockstep = NeedleEnv(trial_seed=5003, **settings), NeedleEnv(5003, **settings)
    expected = run_episodes(one_by_one, act, horizon, seeds, EVALUATION_OPTIONS)
    got = lockstep.lockstep_episodes(act, horizon, seeds, EVALUATION_OPTIONS)
    assert got == expected
    assert pickle.dumps(lockstep.get_state()) == pickle.dumps(one_by_one.get_state())
    # the env steps on from there as the one-by-one env does
    u = np.full(6, 0.01)
    assert pickle.dumps(lockstep.step(u)) == pickle.dumps(one_by_one.step(u))


def test_episodes_that_end_at_different_steps_stop_there():
    """A controller that drives some starts out of a small workspace: those end early."""
    env = NeedleEnv(trial_seed=5005, workspace_radius=3.1)
    seeds = evaluation_seeds(5005, 8)

    def act(obs):
        return np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]) * (1.0 + obs[3])

    act.observation_only = True
    expected = run_episodes(NeedleEnv(trial_seed=5005, workspace_radius=3.1), act, 120, seeds)
    assert env.lockstep_episodes(act, 120, seeds) == expected
    assert len({cost for cost, _ in expected}) == len(seeds)


def test_evaluate_steps_a_policys_episodes_in_lockstep_and_a_callables_one_by_one(
    policy, monkeypatch
):
    env = NeedleEnv(trial_seed=5003)
    act = policy_controller(policy)
    assert is_policy_controller(act) and not is_policy_controller(lambda obs: obs)
    seeds = evaluation_seeds(5006, 5)
    expected = [c for c, _ in run_episodes(NeedleEnv(5003), act, 120, seeds, EVALUATION_OPTIONS)]
    calls = []
    original = NeedleEnv.lockstep_episodes

    def spy(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(NeedleEnv, "lockstep_episodes", spy)
    for controller in (policy, act):
        np.testing.assert_array_equal(evaluate(env, controller, 5, 120, 5006).costs, expected)
    assert len(calls) == 2
    # the supervisor reads the env: its episodes run one by one
    supervisor = evaluate(env, lambda _obs: env.expert_action(), 5, 120, 5006)
    assert len(calls) == 2 and supervisor.mean < np.mean(expected)


def test_a_seed_of_none_is_refused_by_lockstep():
    env = NeedleEnv(trial_seed=1)
    assert env.lockstep_episodes(lambda obs: np.zeros(6), 5, [1, None]) is None
