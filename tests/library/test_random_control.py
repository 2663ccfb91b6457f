"""The matched random control asks exactly its matched counts, but where a roll-out is
shorter (and says so); a reused control restarts on a new D0."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import LinearSVC

from shiv.learner import OnlineLearner
from shiv.notices import ShivWarning
from shiv.selectors import SHIV, RandomQuery
from shiv.supervisor import collect_demonstrations


def d0(n: int = 40, seed: int = 0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    U = (X[:, 0] > 0).astype(int)
    return X, U, LinearSVC().fit(X, U)


def test_counts_are_asked_exactly_and_a_short_roll_out_warns_once():
    """Asking fewer than it matches changes the comparison (not at equal labels there): a
    ShivWarning, which a library user sees without configuring logging (issue 38)."""
    X, U, policy = d0()
    control = RandomQuery(counts=[5, 30, 0], random_state=1).fit(X, U, policy)
    rollout = np.random.default_rng(2).normal(size=(20, 2))
    assert control.is_risky(rollout).sum() == 5
    grown = np.vstack([X, rollout[:5]])
    control.fit(grown, np.r_[U, np.ones(5, dtype=int)], policy)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert control.is_risky(rollout).all()
        control.score(rollout)
        control.explain(rollout)
    lines = [str(w.message) for w in caught if issubclass(w.category, ShivWarning)]
    assert len(lines) == 1 and "iteration 1 asks all 20" in lines[0] and "10 fewer" in lines[0]
    control.fit(np.vstack([grown, rollout]), np.r_[U, np.ones(25, dtype=int)], policy)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert not control.is_risky(rollout).any()
    assert control.iteration_ == 2 and not caught


def test_random_query_takes_a_budget_as_the_command_line_does():
    X, U, policy = d0()
    rollout = np.random.default_rng(3).normal(size=(20, 2))
    by_budget = RandomQuery(budget=0.25, random_state=4).fit(X, U, policy)
    by_rate = RandomQuery(rate=0.25, random_state=4).fit(X, U, policy)
    np.testing.assert_array_equal(by_budget.score(rollout), by_rate.score(rollout))
    assert by_budget.is_risky(rollout).sum() == 5
    with pytest.raises(ValueError, match="exactly one of rate"):
        RandomQuery(budget=0.2, rate=0.2).check_params()
    with pytest.raises(ValueError, match="budget"):
        RandomQuery(budget=1.5).check_params()


def test_a_new_d0_restarts_the_counts_even_when_it_is_not_smaller():
    X, U, policy = d0(40, 0)
    control = RandomQuery(counts=[3, 7], random_state=0)
    control.fit(X, U, policy)
    control.fit(np.vstack([X, X[:2] + 1.0]), np.r_[U, U[:2]], policy)
    assert control.iteration_ == 1
    other_X, other_U, other_policy = d0(50, 1)  # another run's demonstrations, more of them
    control.fit(other_X, other_U, other_policy)
    assert control.iteration_ == 0
    assert control.is_risky(other_X).sum() == 3


class ReachAndStop(PointReachEnv):
    """Point reach whose episode ends at the goal: roll-outs vary in length (as CartPole's)."""

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        return obs, reward, bool(np.linalg.norm(self.goal - self.x) < 0.3), truncated, info


def learn(selector, seed: int):
    env = ReachAndStop(trial_seed=seed)
    X0, U0 = collect_demonstrations(env, 2, 15, seed)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        selector,
        iterations=5,
        horizon=40,
        seed=seed,
        progress=False,
    )
    return learner.learn(X0, U0)


def test_matched_control_asks_the_matched_counts_but_where_its_roll_out_ends_first():
    """The only shortfall of the matched control in the learner is the roll-out's length:
    at every iteration it asks min(the count, its own roll-out's length), and logs each
    iteration where the roll-out was shorter. Matched to SHIV (counts below the roll-out
    lengths here) it asks exactly SHIV's counts; matched to the horizon (episodes end at the
    goal first) it asks each whole roll-out."""
    capped = 0
    for seed in (5000, 5001):
        shiv = learn(SHIV(sigma=1.0, sigma_r=1.0, eps="median"), seed)
        for counts in ([r.n_queried for r in shiv[:-1]], [40] * 5):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                control = learn(RandomQuery(counts=counts, random_state=seed), seed)
            assert len(control) == len(shiv)
            short = 0
            for k, result in enumerate(control[:-1]):
                assert result.n_queried == min(counts[k], len(result.trajectory)), (seed, k)
                short += counts[k] > len(result.trajectory)
            assert len([w for w in caught if issubclass(w.category, ShivWarning)]) == short
            capped += short
    assert capped > 0
