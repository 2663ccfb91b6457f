"""A fixed number of labels per iteration (``budget_labels=n``): every selector, random too,
asks exactly min(n, T) states of each roll-out, also where episodes end early."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge
from test_budget_audit import Scored, Unranked, learn

from shiv.learner import OnlineLearner
from shiv.params import InvalidParameterError
from shiv.rounds import BUDGET_REASON, LearningRounds, budget_size
from shiv.selectors import SHIV, NoveltyOCSVM, RandomQuery
from shiv.supervisor import collect_demonstrations


class EndsEarly(PointReachEnv):
    """Point reaching whose episodes end after a length drawn at ``reset`` (3 to 14 steps),
    as CartPole's end when the pole falls: roll-outs of one run differ in length."""

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        self.steps_left = int(self.np_random.integers(3, 15))
        return obs, info

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        self.steps_left -= 1
        return obs, reward, self.steps_left <= 0, truncated, info


def learn_early(selector, seed=0, **settings):
    env = EndsEarly(trial_seed=seed)
    X0, U0 = collect_demonstrations(env, 2, 20, seed)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        selector,
        iterations=6,
        horizon=30,
        seed=seed,
        progress=False,
        **settings,
    )
    return learner.learn(X0, U0)


SELECTORS = {
    "random": lambda: RandomQuery(rate=1.0, random_state=3),
    "random at its own small rate": lambda: RandomQuery(rate=0.05, random_state=3),
    "shiv": lambda: SHIV(sigma=3.0, sigma_r=1.0),
    "novelty": lambda: NoveltyOCSVM(sigma=3.0),
    "scored": Scored,
}


@pytest.mark.parametrize("name", list(SELECTORS))
def test_every_selector_asks_exactly_n_labels_per_iteration_where_episodes_end_early(name):
    n = 6
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # random says nothing: every selector asks min(n, T)
        history = learn_early(SELECTORS[name](), budget_labels=n)
    lengths = [len(h.trajectory) for h in history]
    assert min(lengths) < n < max(lengths)  # both cases: a roll-out shorter than n, and longer
    asked = [h.n_queried for h in history]
    assert asked[:-1] == [min(n, T) for T in lengths[:-1]] and asked[-1] == 0
    assert history[-1].states_labeled == sum(asked)
    for h in history[:-1]:
        assert sum(h.flags.values()) == pytest.approx(h.query_rate)


def test_a_share_of_each_roll_out_asks_different_numbers_there():
    history = learn_early(SHIV(sigma=3.0, sigma_r=1.0), budget=0.4)
    asked = [h.n_queried for h in history[:-1]]
    assert asked == [round(0.4 * len(h.trajectory)) for h in history[:-1]]
    assert len(set(asked)) > 1  # what budget_labels is for


def test_n_labels_are_the_n_highest_scores_with_the_budget_reason():
    rounds = LearningRounds(KernelRidge(), Scored(), np.zeros((2, 2)), np.zeros((2, 2)))
    states = np.array([[0.9, 0], [0.4, 0], [0.0, 0], [0.3, 0]])  # scores .7, .2, -.2, .1
    np.testing.assert_array_equal(rounds.flag(states, budget_labels=2, random_state=0), [0, 1])
    picked = rounds.flag(states, budget_labels=4, random_state=0)
    np.testing.assert_array_equal(picked, [0, 1, 2, 3])
    np.testing.assert_array_equal(rounds.reasons_[BUDGET_REASON], [False, False, True, False])
    np.testing.assert_array_equal(rounds.flag(states, budget_labels=9), [0, 1, 2, 3])
    assert budget_size(4, None, 9) == 4 and budget_size(20, 0.25, None) == 5


def test_n_labels_on_full_length_roll_outs_equal_the_same_share():
    # T = 20 every time: budget_labels=5 and budget=0.25 ask the same states.
    by_labels, asked_labels = learn(Scored(), seed=3, budget_labels=5)
    by_share, asked_share = learn(Scored(), seed=3, budget=0.25)
    assert [h.n_queried for h in by_labels] == [5, 5, 5, 0]
    for a, b in zip(asked_labels.asked, asked_share.asked, strict=True):
        np.testing.assert_array_equal(a, b)
    assert [h.cost for h in by_labels] == [h.cost for h in by_share]


def test_budget_labels_refuses_a_share_too_a_bad_count_and_a_selector_without_score():
    with pytest.raises(ValueError, match=r"^budget=0\.1 and budget_labels=5: give one"):
        learn(Scored(), budget=0.1, budget_labels=5)
    with pytest.raises(InvalidParameterError, match="budget_labels"):
        learn(Scored(), budget_labels=0)
    with pytest.raises(InvalidParameterError, match="budget_labels"):
        learn(Scored(), budget_labels=2.5)
    with pytest.raises(TypeError, match=r"^budget_labels=3 needs a selector with score"):
        learn(Unranked(), budget_labels=3)


def test_a_checkpoint_of_one_budget_does_not_resume_another(tmp_path):
    env = PointReachEnv(trial_seed=0)
    X0, U0 = collect_demonstrations(env, 2, 15, 0)

    def fingerprint(**settings):
        learner = OnlineLearner(
            env, KernelRidge(), Scored(), iterations=2, horizon=10, seed=0, **settings
        )
        return learner._fingerprint(X0, U0)

    assert len({fingerprint(), fingerprint(budget_labels=4), fingerprint(budget_labels=5)}) == 3
    assert fingerprint(budget=0.2) == fingerprint(budget=0.2, budget_labels=None)
