"""Normalised performance, learning curves and the query reduction at matched performance."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from shiv.experiments.measures import (
    labels_to_reach,
    learning_curves,
    normalisation_constants,
    pad_runs,
    query_reduction,
    with_performance,
)


def make_runs(method: str, labels_per_iter: int, costs: list[float], seeds=(0, 1)) -> list[dict]:
    return [
        {
            "method": method,
            "seed": s,
            "iteration": k,
            "states_labeled": k * labels_per_iter,
            "cost": c + 0.1 * s,
            "supervisor_cost": 1.0,
        }
        for s in seeds
        for k, c in enumerate(costs)
    ]


@pytest.fixture
def frame() -> pd.DataFrame:
    dagger = make_runs("dagger", 100, [10.0, 6.0, 2.0, 1.0])
    shiv = make_runs("shiv", 30, [10.0, 5.0, 1.0, 1.0])
    return pd.DataFrame(dagger + shiv)


def test_normalisation_uses_iteration_zero_and_supervisor(frame):
    c_base, c_sup = normalisation_constants(frame)
    assert c_base == pytest.approx(10.05) and c_sup == 1.0
    perf = with_performance(frame)
    base = perf[perf["iteration"] == 0]["performance"]
    assert base.mean() == pytest.approx(0.0)


def test_curves_have_mean_and_standard_error(frame):
    curves = learning_curves(frame)
    row = curves[(curves["method"] == "dagger") & (curves["iteration"] == 1)].iloc[0]
    assert row["n_runs"] == 2
    assert row["states_labeled_mean"] == 100
    assert row["cost_mean"] == pytest.approx(6.05)
    assert row["cost_se"] == pytest.approx(np.std([6.0, 6.1], ddof=1) / np.sqrt(2))


def test_labels_to_reach_interpolates():
    curve = pd.DataFrame(
        {
            "iteration": [0, 1, 2],
            "states_labeled_mean": [0, 100, 200],
            "performance_mean": [0, 0.5, 1.0],
        }
    )
    assert labels_to_reach(curve, 0.75) == pytest.approx(150)
    assert labels_to_reach(curve, 0.0) == 0
    assert np.isnan(labels_to_reach(curve, 1.1))


def test_query_reduction(frame):
    curves = learning_curves(frame)
    result = query_reduction(curves, 0.9)
    expected = 1 - result["labels_shiv"] / result["labels_dagger"]
    assert result["reduction"] == pytest.approx(expected)
    assert 0 < result["reduction"] < 1


def test_runs_that_stop_early_are_carried_forward():
    frame = pd.DataFrame(
        make_runs("shiv", 10, [5.0, 0.0], seeds=(0,))
        + make_runs("dagger", 10, [5.0, 3.0, 0.0], seeds=(0,))
    )
    padded = pad_runs(frame)
    shiv = padded[padded["method"] == "shiv"].sort_values("iteration")
    assert list(shiv["iteration"]) == [0, 1, 2]
    assert list(shiv["states_labeled"]) == [0, 10, 10]
    assert list(shiv["cost"]) == [5.0, 0.0, 0.0]
