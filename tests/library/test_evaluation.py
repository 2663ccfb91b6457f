"""Evaluation episodes: their own start states, their standard error, and no effect on learning."""

from __future__ import annotations

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge

from shiv import OnlineLearner, collect_demonstrations, derive_seed, rollout
from shiv.domains.driving import DrivingEnv
from shiv.domains.grasping import GraspingEnv
from shiv.evaluation import (
    EVALUATION_OPTIONS,
    evaluate,
    evaluation_measures,
    evaluation_seeds,
    supervisor_evaluation,
)
from shiv.selectors import AskAlways


def test_evaluation_seeds_are_a_stream_of_their_own():
    seeds = evaluation_seeds(7, 5)
    assert seeds == evaluation_seeds(7, 5) and len(set(seeds)) == 5
    assert seeds[:3] == evaluation_seeds(7, 3)  # more episodes add, never shift
    assert not set(seeds) & {derive_seed(7, "rollout", k) for k in range(100)}
    assert seeds != evaluation_seeds(8, 5)


def test_evaluate_is_the_mean_and_standard_error_of_its_episodes():
    env = PointReachEnv()
    still = lambda obs: np.zeros(2)  # noqa: E731
    result = evaluate(env, still, 4, 10, seed=3)
    costs = [rollout(env, still, 10, s).cost for s in evaluation_seeds(3, 4)]
    np.testing.assert_array_equal(result.costs, costs)
    assert result.mean == pytest.approx(np.mean(costs))
    assert result.se == pytest.approx(np.std(costs, ddof=1) / 2.0)
    assert np.isnan(evaluate(env, still, 1, 10, seed=3).se)
    assert evaluation_measures(result) == {"eval_cost": result.mean, "eval_cost_se": result.se}


def test_the_supervisor_is_measured_on_the_same_start_states():
    env = PointReachEnv()
    by_hand = evaluate(env, lambda obs: env.expert_action(), 3, 15, seed=1)
    c_sup = supervisor_evaluation(env, 3, 15, seed=1)
    np.testing.assert_array_equal(c_sup.costs, by_hand.costs)
    assert c_sup.mean < evaluate(env, lambda obs: np.zeros(2), 3, 15, seed=1).mean


def learn(**settings):
    env = PointReachEnv(trial_seed=1)
    X0, U0 = collect_demonstrations(env, 2, 15, 1)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        AskAlways(),
        iterations=3,
        horizon=20,
        seed=1,
        progress=False,
        **settings,
    )
    return learner.learn(X0, U0)


def test_evaluation_episodes_measure_every_iteration_and_change_no_learning_value():
    plain = learn()
    evaluated = learn(eval_episodes=3, eval_horizon=8)
    for a, b in zip(plain, evaluated, strict=True):
        assert (a.cost, a.train_error, a.n_train, a.states_labeled) == (
            b.cost,
            b.train_error,
            b.n_train,
            b.states_labeled,
        )
        assert a.measures == {} and a.timings["eval"] == 0.0
        assert set(b.measures) == {"eval_cost", "eval_cost_se"} and b.timings["eval"] > 0.0
        assert b.measures["eval_cost_se"] > 0.0
    # the evaluation of iteration 0 is pi_0 on the run's evaluation episodes
    env = PointReachEnv(trial_seed=1)
    X0, U0 = collect_demonstrations(env, 2, 15, 1)
    pi0 = KernelRidge(kernel="rbf").fit(X0, U0)
    assert evaluated[0].measures["eval_cost"] == evaluate(env, pi0, 3, 8, seed=1).mean


def test_driving_evaluation_starts_anywhere_along_the_lap():
    env = DrivingEnv(trial_seed=5000)
    learning = []
    evaluation = []
    for seed in range(8):
        env.reset(seed=seed)
        learning.append(env.get_state().car.s)
        env.reset(seed=seed, options=EVALUATION_OPTIONS)
        evaluation.append(env.get_state().car.s)
    assert np.ptp(learning) <= 2 * env.start_jitter + 1.0  # the learning roll-outs' start
    assert np.ptp(evaluation) > env.track.perimeter / 3


def test_grasping_evaluation_reports_success_and_knocked_objects():
    env = GraspingEnv(trial_seed=5000)
    c_sup = supervisor_evaluation(env, 2, 200, seed=5000)
    assert set(c_sup.extras) == {"success_rate", "knocked"}
    assert 0.0 <= c_sup.extras["success_rate"] <= 1.0 and c_sup.extras["knocked"] >= 0.0
    # the cost is knocked + 10 x (not grasped), so the extras account for it exactly
    assert c_sup.mean == pytest.approx(
        c_sup.extras["knocked"] + 10 * (1 - c_sup.extras["success_rate"])
    )


def test_eval_iterations_ends_scores_only_the_first_and_the_last_policy():
    every = learn(eval_episodes=3, eval_horizon=8, audit=True)
    ends = learn(eval_episodes=3, eval_horizon=8, audit=True, eval_iterations="ends")
    assert [bool(r.measures.get("eval_cost") is not None) for r in ends] == [
        True,
        False,
        False,
        True,
    ]
    for a, b in zip(every, ends, strict=True):
        skipped = {k: v for k, v in a.measures.items() if k.startswith("eval_")}
        kept = {k: v for k, v in a.measures.items() if k not in skipped}
        assert (a.cost, a.train_error, a.n_train, a.states_labeled, a.n_queried) == (
            b.cost,
            b.train_error,
            b.n_train,
            b.states_labeled,
            b.n_queried,
        )
        if b.iteration in (0, 3):
            assert b.measures == a.measures
        else:
            assert b.measures == kept and b.timings["eval"] == 0.0


def test_eval_iterations_ends_scores_the_iteration_the_stop_rule_ends_at():
    costs = [r.cost for r in learn()]
    stop = next(c for k, c in enumerate(costs) if k > 0 and c < min(costs[:k]))
    every = learn(eval_episodes=2, eval_horizon=8, stop_cost=stop)
    ends = learn(eval_episodes=2, eval_horizon=8, stop_cost=stop, eval_iterations="ends")
    # stopped at an iteration that is neither iteration 0 nor the last of the schedule
    assert 1 < len(ends) == len(every) < len(costs)
    assert ends[-1].measures == every[-1].measures and "eval_cost" in ends[-1].measures
    with pytest.raises(ValueError, match="eval_iterations"):
        learn(eval_episodes=2, eval_iterations="middle")
