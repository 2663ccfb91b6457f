"""The paper's claim on the toy domain of examples/point_reach.py: from the same
demonstrations, SHIV asks the supervisor about fewer states than DAgger (AskAlways) and its
policy ends at the same cost (paper Sec. VI: equal performance, fewer queries)."""

from __future__ import annotations

import numpy as np
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge

from shiv import SHIV, AskAlways, OnlineLearner, collect_demonstrations

TRIALS = (0, 1, 2, 3)
ITERATIONS, HORIZON = 6, 40


def final_labels_and_cost(selector, trial: int) -> tuple[int, float, float]:
    """States labelled, the D0 policy's cost and the last policy's cost of one trial."""
    env = PointReachEnv(trial_seed=trial)
    X0, U0 = collect_demonstrations(env, episodes=2, horizon=HORIZON, seed=trial)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        selector,
        iterations=ITERATIONS,
        horizon=HORIZON,
        seed=trial,
        progress=False,
    )
    history = learner.learn(X0, U0)
    return history[-1].states_labeled, history[0].cost, history[-1].cost


def test_shiv_asks_fewer_labels_than_dagger_at_equal_final_cost():
    dagger = np.array([final_labels_and_cost(AskAlways(), t) for t in TRIALS])
    shiv = np.array([final_labels_and_cost(SHIV(sigma=3.0, sigma_r=1.0), t) for t in TRIALS])
    # DAgger labels every roll-out state of the 6 labelled iterations.
    np.testing.assert_array_equal(dagger[:, 0], ITERATIONS * HORIZON)
    # Measured: SHIV asks 201, 177, 210 and 146 of those 240 states (0.77 of them overall).
    assert np.all(shiv[:, 0] < dagger[:, 0])
    assert shiv[:, 0].sum() <= 0.85 * dagger[:, 0].sum()
    # Both learn (measured: the D0 policies end 0.113 from the goal on average, the last
    # ones 0.057), and they end at the same cost (0.0565 against DAgger's 0.0570).
    start, dagger_end, shiv_end = dagger[:, 1].mean(), dagger[:, 2].mean(), shiv[:, 2].mean()
    assert dagger_end < 0.6 * start and shiv_end < 0.6 * start
    assert abs(shiv_end - dagger_end) < 0.01
