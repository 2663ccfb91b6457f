"""The learner loop on a tiny domain: counting, aggregation, early stop, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge

from shiv.learner import OnlineLearner
from shiv.rollout import rollout
from shiv.supervisor import collect_demonstrations, supervisor_cost


class FlagEvery:
    """A selector that flags every ``step``-th state (and records what it was fitted on)."""

    def __init__(self, step: int) -> None:
        self.step = step

    def fit(self, X, U, policy):
        self.n_fit_ = len(X)
        return self

    def is_risky(self, X):
        risky = np.zeros(len(X), dtype=bool)
        risky[:: self.step] = True
        return risky


def learn(selector, iterations=3, horizon=20, seed=0, stop_cost=None):
    env = PointReachEnv(trial_seed=seed)
    X0, U0 = collect_demonstrations(env, 2, 15, seed)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        selector,
        iterations=iterations,
        horizon=horizon,
        seed=seed,
        stop_cost=stop_cost,
        progress=False,
    )
    return learner.learn(X0, U0), len(X0)


def test_dagger_labels_every_visited_state():
    history, d0 = learn(FlagEvery(1), iterations=3, horizon=20)
    assert [h.iteration for h in history] == [0, 1, 2, 3]
    assert [h.states_labeled for h in history] == [0, 20, 40, 60]
    assert [h.n_train for h in history] == [d0, d0 + 20, d0 + 40, d0 + 60]
    assert all(h.query_rate == 1.0 for h in history[:-1])
    assert np.isnan(history[-1].query_rate)


def test_selective_queries_only_label_risky_states():
    selector = FlagEvery(4)
    history, d0 = learn(selector, iterations=2, horizon=20)
    assert [h.states_labeled for h in history] == [0, 5, 10]
    assert history[0].query_rate == pytest.approx(0.25)
    assert selector.n_fit_ == d0 + 5


def test_stop_cost_ends_learning_early():
    history, _ = learn(FlagEvery(1), iterations=10, stop_cost=1e9)
    assert len(history) == 1


def test_same_seed_same_history():
    a, _ = learn(FlagEvery(2), seed=3)
    b, _ = learn(FlagEvery(2), seed=3)
    assert [h.cost for h in a] == [h.cost for h in b]
    assert [h.train_error for h in a] == [h.train_error for h in b]


def test_iteration_zero_is_the_same_for_every_method():
    always, _ = learn(FlagEvery(1), seed=5)
    rarely, _ = learn(FlagEvery(7), seed=5)
    assert always[0].cost == rarely[0].cost


def test_rollout_records_states_before_their_controls():
    env = PointReachEnv()
    traj = rollout(env, lambda obs: np.array([1.0, 0.0]), horizon=5, seed=0)
    assert len(traj) == 5 and traj.features.shape == (5, 2)
    env.set_state(traj.snapshots[2])
    np.testing.assert_allclose(env.get_state(), traj.features[2])
    np.testing.assert_allclose(traj.features[3] - traj.features[2], [0.1, 0.0])


def test_supervisor_beats_a_still_policy():
    env = PointReachEnv()
    still = rollout(env, lambda obs: np.zeros(2), 40, seed=0).cost
    assert supervisor_cost(env, episodes=2, horizon=40, seed=0) < 0.2 * still


def test_each_iteration_reports_where_its_time_went():
    history, _ = learn(FlagEvery(1), iterations=1)
    phases = {
        "policy_fit",
        "rollout",
        "selector_fit",
        "selector_score",
        "supervisor",
        "audit",
        "eval",
    }
    assert set(history[0].timings) == phases
    assert all(t >= 0 for t in history[0].timings.values())
    assert history[-1].timings["selector_fit"] == 0.0  # the last roll-out is not labelled


def test_after_learning_the_policy_and_d_are_kept():
    env = PointReachEnv(trial_seed=0)
    X0, U0 = collect_demonstrations(env, 2, 15, 0)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        FlagEvery(2),
        iterations=2,
        horizon=20,
        seed=0,
        progress=False,
    )
    history = learner.learn(X0, U0)
    assert learner.policy_.predict(X0).shape == U0.shape
    assert learner.X_.shape == (len(X0) + history[-1].states_labeled, X0.shape[1])
    assert learner.U_.shape == (len(learner.X_), U0.shape[1])
    np.testing.assert_array_equal(learner.X_[: len(X0)], X0)


def make_learner(env=None, estimator=None, **settings):
    defaults = {"iterations": 1, "horizon": 5, "seed": 0, "progress": False}
    return OnlineLearner(
        env if env is not None else PointReachEnv(),
        estimator if estimator is not None else KernelRidge(),
        FlagEvery(1),
        **{**defaults, **settings},
    )


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("iterations", -1),
        ("iterations", 2.5),
        ("iterations", True),
        ("horizon", 0),
        ("eval_episodes", -1),
        ("eval_horizon", 0),
        ("budget", 0.0),
        ("budget", 1.5),
        ("budget", float("nan")),
        ("d_dtype", "float16"),
    ],
)
def test_bad_settings_fail_before_any_work_naming_the_key(key, value):
    env = PointReachEnv()
    X0, U0 = collect_demonstrations(env, 1, 5, 0)
    with pytest.raises(ValueError, match=f"^{key}=") as err:
        make_learner(env, **{key: value}).learn(X0, U0)
    assert "\n" not in str(err.value)


class BareEnv:
    """A Gymnasium-like env without the ShivEnv methods."""

    def reset(self, *, seed=None):
        return np.zeros(2), {}

    def step(self, action):
        return np.zeros(2), 0.0, False, False, {}

    def get_state(self):
        return None


def test_an_env_without_shiv_methods_is_named_in_one_line():
    with pytest.raises(TypeError) as err:
        make_learner(BareEnv()).learn(np.zeros((3, 2)), np.zeros((3, 2)))
    message = str(err.value)
    assert "set_state, expert_action, episode_cost" in message and "get_state" not in message
    assert "\n" not in message


def test_a_wrapped_shiv_env_is_pointed_to_its_unwrapped_self():
    import gymnasium as gym

    wrapped = gym.wrappers.TimeLimit(PointReachEnv(), max_episode_steps=5)
    if callable(getattr(wrapped, "get_state", None)):
        pytest.skip("Gymnasium < 1.0 wrappers forward attributes: a wrapped ShivEnv works as is")
    with pytest.raises(TypeError, match="env.unwrapped"):
        make_learner(wrapped).learn(np.zeros((3, 2)), np.zeros((3, 2)))


class DiscreteReach(PointReachEnv):
    control_type = "discrete"


def test_a_regressor_on_discrete_controls_and_a_classifier_on_continuous_are_refused():
    from sklearn.svm import LinearSVC

    X0, U0 = np.zeros((3, 2)), np.zeros(3, dtype=int)
    with pytest.raises(ValueError, match="regressor but DiscreteReach has discrete controls"):
        make_learner(DiscreteReach(), KernelRidge()).learn(X0, U0)
    with pytest.raises(ValueError, match="classifier but PointReachEnv has continuous controls"):
        make_learner(PointReachEnv(), LinearSVC()).learn(X0, U0)


def test_zero_iterations_give_the_d0_policy_only():
    env = PointReachEnv()
    X0, U0 = collect_demonstrations(env, 1, 10, 0)
    history = make_learner(env, iterations=0).learn(X0, U0)
    assert [h.iteration for h in history] == [0] and history[0].n_queried == 0


def test_derive_seed_is_public():
    import shiv

    assert shiv.derive_seed(3, "rollout", 1) == shiv.seeding.derive_seed(3, "rollout", 1)


def test_the_log_line_gives_the_cost_with_its_unit_and_the_supervisors(caplog):
    from shiv.domains.needle import NeedleEnv
    from shiv.learner import describe_cost

    env = NeedleEnv(trial_seed=0, horizon=10, demo_horizon=10)
    X0, U0 = collect_demonstrations(env, 1, 10, 0)
    learner = OnlineLearner(
        env,
        KernelRidge(),
        FlagEvery(3),
        iterations=1,
        horizon=10,
        seed=0,
        progress=False,
        reference_cost=1.25,
        eval_episodes=2,
        description="needle",
    )
    with caplog.at_level("INFO", logger="shiv.learner"):
        history = learner.learn(X0, U0)
    line = next(r.getMessage() for r in caplog.records if "iteration 1/1" in r.getMessage())
    cost = history[1].cost
    assert f"iteration 1/1: cost {cost:.4g} cm (supervisor 1.25), evaluation " in line
    assert line.endswith("cm, 4 states labelled so far, evaluated only")
    assert describe_cost(history[0], "cost") == (
        f"cost {history[0].cost:.4g}, evaluation {history[0].measures['eval_cost']:.4g} +- "
        f"{history[0].measures['eval_cost_se']:.2g}"
    )
