"""Equal budgets (the top round(b x T) scores of each roll-out) and the audit of every state."""

from __future__ import annotations

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge

from shiv.evaluation import audit, truly_risky
from shiv.learner import OnlineLearner
from shiv.rollout import rollout
from shiv.rounds import BUDGET_REASON, LearningRounds, reported_reasons, top_scores
from shiv.supervisor import Supervisor, collect_demonstrations


class Scored:
    """Scores a state by its first coordinate rounded to 0.1 (so scores tie) minus 0.2;
    flags ``far`` above 0.5, ``near`` in (0, 0.5]: score > 0 is the own rule."""

    flag_reasons = ("far", "near")

    def fit(self, X, U, policy):
        return self

    def score(self, X):
        return np.round(np.asarray(X)[:, 0], 1) - 0.2

    def is_risky(self, X):
        return self.score(X) > 0

    def explain(self, X):
        s = self.score(X)
        return {"far": s > 0.5, "near": (s > 0) & (s <= 0.5)}


class Unranked(Scored):
    score = None


class Recording(Supervisor):
    """The scripted supervisor, remembering which roll-out steps it was asked about."""

    def __init__(self, env):
        super().__init__(env)
        self.asked = []

    def label(self, snapshots, request=None):
        self.asked.append(np.asarray(request.indices).copy())
        return super().label(snapshots, request)


def learn(selector, seed=0, iterations=3, horizon=20, **settings):
    env = PointReachEnv(trial_seed=seed)
    X0, U0 = collect_demonstrations(env, 2, 15, seed)
    supervisor = Recording(env)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        selector,
        iterations=iterations,
        horizon=horizon,
        seed=seed,
        progress=False,
        supervisor=supervisor,
        **settings,
    )
    return learner.learn(X0, U0), supervisor


@pytest.mark.parametrize("budget", [0.05, 0.25, 0.5, 1.0])
def test_a_budget_asks_round_b_t_of_the_highest_scores_at_every_online_iteration(budget):
    history, supervisor = learn(Scored(), budget=budget)
    want = int(round(budget * 20))
    assert [h.n_queried for h in history] == [want, want, want, 0]
    assert [h.states_labeled for h in history] == [0, want, 2 * want, 3 * want]
    for h, asked in zip(history, supervisor.asked, strict=False):
        scores = Scored().score(h.trajectory.features)
        others = np.delete(scores, asked)
        if want and others.size:
            assert scores[asked].min() >= others.max()


def test_the_flag_shares_partition_the_picked_states_with_a_budget_reason():
    history, supervisor = learn(Scored(), budget=0.9)
    for h, asked in zip(history[:-1], supervisor.asked, strict=True):
        assert set(h.flags) == {"far", "near", BUDGET_REASON}
        assert sum(h.flags.values()) == pytest.approx(h.query_rate)
        own = Scored().is_risky(h.trajectory.features)
        # the states the own rule would not flag but the budget asked
        assert h.flags[BUDGET_REASON] == pytest.approx(np.sum(~own[asked]) / 20)
    assert reported_reasons(Scored(), 0.9) == ("far", "near", BUDGET_REASON)
    assert reported_reasons(Scored()) == ("far", "near")


def test_a_small_budget_keeps_only_own_reasons_and_drops_the_lowest_flags():
    rounds = LearningRounds(KernelRidge(), Scored(), np.zeros((2, 2)), np.zeros((2, 2)))
    states = np.array([[0.9, 0], [0.4, 0], [0.0, 0], [0.3, 0]])  # scores .7, .2, -.2, .1
    picked = rounds.flag(states, budget=0.5, random_state=0)
    np.testing.assert_array_equal(picked, [0, 1])
    np.testing.assert_array_equal(rounds.reasons_["far"], [True, False, False, False])
    np.testing.assert_array_equal(rounds.reasons_["near"], [False, True, False, False])
    assert not rounds.reasons_[BUDGET_REASON].any()
    own = rounds.flag(states)
    np.testing.assert_array_equal(own, [0, 1, 3])
    assert BUDGET_REASON not in rounds.reasons_


def test_ties_are_broken_by_the_seed_and_the_iteration():
    scores = np.zeros(50)
    a = top_scores(scores, 10, np.random.default_rng(1))
    assert a.size == 10 and np.all(np.diff(a) > 0)
    np.testing.assert_array_equal(a, top_scores(scores, 10, np.random.default_rng(1)))
    assert not np.array_equal(a, top_scores(scores, 10, np.random.default_rng(2)))
    np.testing.assert_array_equal(
        top_scores(np.array([0.0, 2.0, 1.0, 2.0]), 3, np.random.default_rng(0)), [1, 2, 3]
    )

    class Flat(Scored):
        def score(self, X):
            return np.zeros(len(X))

    _, first = learn(Flat(), seed=4, budget=0.3)
    _, again = learn(Flat(), seed=4, budget=0.3)
    for x, y in zip(first.asked, again.asked, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(first.asked[0], first.asked[1])  # each iteration its own draw


def test_no_budget_is_the_selectors_own_rule():
    history, supervisor = learn(Scored())
    assert sum(h.n_queried > 0 for h in history) >= 2
    for h, asked in zip([h for h in history if h.n_queried], supervisor.asked, strict=True):
        np.testing.assert_array_equal(
            asked, np.flatnonzero(Scored().is_risky(h.trajectory.features))
        )
        assert BUDGET_REASON not in h.flags


def test_a_budget_needs_a_selector_that_scores():
    with pytest.raises(TypeError, match=r"^budget=0.1 needs a selector with score\(X\).*Unranked"):
        learn(Unranked(), budget=0.1)


def without_clocks(history):
    rows = []
    for h in history:
        rows.append(
            (h.iteration, h.states_labeled, h.n_train, h.cost, h.train_error, h.query_rate)
            + (h.n_queried, tuple(sorted(h.flags.items())))
        )
    return rows


def test_the_audit_labels_for_the_record_only():
    plain, plain_supervisor = learn(Scored(), seed=2)
    audited, supervisor = learn(Scored(), seed=2, audit=True)
    np.testing.assert_equal(without_clocks(audited), without_clocks(plain))
    assert supervisor.queries == plain_supervisor.queries == audited[-1].states_labeled
    assert sum(h.n_queried for h in audited) == audited[-1].states_labeled
    keys = {"audit_risky_rate", "audit_recall", "audit_precision_far", "audit_precision_near"}
    for h in audited[:-1]:
        assert set(h.measures) == keys
        assert 0.0 <= h.measures["audit_risky_rate"] <= 1.0
        assert h.timings["audit"] > 0.0
    assert audited[-1].measures == {} and audited[-1].timings["audit"] == 0.0
    assert all(h.measures == {} and h.timings["audit"] == 0.0 for h in plain)


def test_audit_measures_by_hand_on_a_regressor():
    env = PointReachEnv()
    # a policy that always steers +x: wrong wherever the expert heads elsewhere
    trajectory = rollout(env, lambda obs: np.array([1.0, 0.0]), 12, seed=0)
    expert = []
    for snapshot in trajectory.snapshots:
        env.set_state(snapshot)
        expert.append(env.expert_action())
    errors = np.linalg.norm(np.array(expert) - [1.0, 0.0], axis=1)
    train_loss = np.concatenate([errors, [errors.max() + 1.0]])  # eps = its median
    risky = errors > np.median(train_loss)
    asked = np.array([0, 5, 11])
    far = np.zeros(12, dtype=bool)
    far[[0, 5]] = True
    near = np.zeros(12, dtype=bool)
    near[11] = True
    nothing = np.zeros(12, dtype=bool)

    class Policy(KernelRidge):
        pass

    measures = audit(
        env, Policy(), trajectory, train_loss, asked, {"far": far, "near": near, "none": nothing}
    )
    assert 0 < risky.sum() < 12  # the test sees both kinds of state
    assert measures["audit_risky_rate"] == pytest.approx(risky.mean())
    assert measures["audit_recall"] == pytest.approx(np.isin(np.flatnonzero(risky), asked).mean())
    assert measures["audit_precision_far"] == pytest.approx(risky[[0, 5]].mean())
    assert measures["audit_precision_near"] == pytest.approx(float(risky[11]))
    assert np.isnan(measures["audit_precision_none"])


def test_a_classifier_is_truly_wrong_where_its_action_differs():
    from sklearn.svm import LinearSVC

    risky = truly_risky(LinearSVC(), [0, 1, 2, 2], [0, 2, 2, 1], np.zeros(3))
    np.testing.assert_array_equal(risky, [False, True, False, True])
