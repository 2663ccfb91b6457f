"""D's storage (paper Sec. V, Step 2: aggregation): growth in place, dtype, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from point_reach import PointReachEnv
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import LinearSVC

from shiv.learner import OnlineLearner
from shiv.rounds import LearningRounds, RowBuffer
from shiv.selectors import AskAlways
from shiv.supervisor import collect_demonstrations


def batches(seed: int, sizes: list[int], d: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(k, d)) for k in sizes]


def test_row_buffer_holds_what_vstack_would_whatever_the_capacity():
    parts = batches(0, [5, 1, 0, 300, 2, 1500, 3])
    expected = np.vstack(parts)
    for capacity in (0, 6, 10_000):
        buf = RowBuffer(parts[0], np.float64, capacity)
        for part in parts[1:]:
            buf.append(part)
        assert len(buf) == len(expected)
        np.testing.assert_array_equal(buf.view(), expected)
        assert buf.view().flags.c_contiguous
        assert buf.capacity >= len(expected)


def test_row_buffer_grows_geometrically_not_per_append():
    buf = RowBuffer(np.zeros((10, 3)), np.float64, 0)
    capacities = {buf.capacity}
    for _ in range(5000):
        buf.append(np.ones((1, 3)))
        capacities.add(buf.capacity)
    assert len(buf) == 5010
    # one reallocation to 10 + 1 + 1,024 rows, then x1.5: a handful, not 5,000
    assert len(capacities) <= 6
    assert buf.view()[:10].sum() == 0 and buf.view()[10:].sum() == 3 * 5000


def test_a_reserved_capacity_is_never_reallocated():
    buf = RowBuffer(np.zeros((4, 2)), np.float32, 100)
    data = buf._data
    for _ in range(48):
        buf.append(np.ones((2, 2)))
    assert buf._data is data and len(buf) == 100


def test_views_are_read_only():
    buf = RowBuffer(np.zeros((3, 2)), np.float64)
    with pytest.raises(ValueError):
        buf.view()[0, 0] = 1.0


def test_rounds_store_states_in_the_asked_dtype_and_keep_the_controls_dtype():
    X = np.random.default_rng(1).normal(size=(80, 4))
    U = (X[:, 0] > 0).astype(np.int64)
    for dtype in ("float64", "float32"):
        rounds = LearningRounds(LinearSVC(), AskAlways(), X[:40], U[:40], dtype=dtype)
        rounds.aggregate(X[40:], U[40:])
        assert rounds.X.dtype == np.dtype(dtype) and rounds.U.dtype == np.int64
        np.testing.assert_array_equal(rounds.X, X.astype(dtype))
        np.testing.assert_array_equal(rounds.U, U)
    with pytest.raises(ValueError, match="dtype"):
        LearningRounds(LinearSVC(), AskAlways(), X, U, dtype="float16")


def test_float32_storage_of_float32_states_is_exact():
    X = np.random.default_rng(2).normal(size=(50, 3)).astype(np.float32)
    rounds = LearningRounds(LinearSVC(), AskAlways(), X[:20].astype(np.float64), np.zeros(20))
    wide = LearningRounds(LinearSVC(), AskAlways(), X[:20], np.zeros(20), dtype="float32")
    for r in (rounds, wide):
        r.aggregate(X[20:].astype(np.float64), np.ones(30))
    np.testing.assert_array_equal(rounds.X, wide.X)


def learn(**kwargs):
    env = PointReachEnv(trial_seed=4)
    X0, U0 = collect_demonstrations(env, 2, 15, 4)
    learner = OnlineLearner(
        env,
        KernelRidge(kernel="rbf"),
        AskAlways(),
        iterations=3,
        horizon=20,
        seed=4,
        progress=False,
        **kwargs,
    )
    return learner.learn(X0, U0)


def test_the_learner_is_deterministic_and_float64_storage_is_the_default():
    a, b = learn(), learn(d_dtype="float64")
    assert [h.cost for h in a] == [h.cost for h in b]
    assert [h.train_error for h in a] == [h.train_error for h in b]
    assert [h.n_train for h in a] == [h.n_train for h in b]


def test_keep_trajectories_false_keeps_only_the_last_roll_out():
    kept, dropped = learn(), learn(keep_trajectories=False)
    assert all(h.trajectory is not None for h in kept)
    assert [h.trajectory is None for h in dropped] == [True, True, True, False]
    assert [h.cost for h in kept] == [h.cost for h in dropped]
    np.testing.assert_array_equal(kept[-1].trajectory.features, dropped[-1].trajectory.features)


def test_the_view_is_one_object_until_the_next_append():
    # scikit-learn's euclidean_distances(X, X) zeroes the diagonal only when Y is X
    rounds = LearningRounds(LinearSVC(), AskAlways(), np.zeros((3, 2)), np.zeros(3))
    first = rounds.X
    assert rounds.X is first
    rounds.aggregate(np.ones((1, 2)), np.ones(1))
    assert rounds.X is not first and rounds.X is rounds.X and len(rounds.X) == 4


def test_aggregate_refuses_a_wrong_width_in_one_line():
    rounds = LearningRounds(KernelRidge(), AskAlways(), np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(
        ValueError, match=r"rows of D's 3 features, shape \(m, 3\); got shape \(2, 5\)"
    ):
        rounds.aggregate(np.zeros((2, 5)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"controls of shape \(2, 2\)"):
        rounds.aggregate(np.zeros((2, 3)), np.zeros((2, 3)))
    rounds.aggregate(np.ones(3), np.ones(2))  # a single state and its control
    assert rounds.X.shape == (5, 3) and rounds.U.shape == (5, 2)


def test_a_pickled_buffer_keeps_its_rows_capacity_and_growth():
    import pickle

    buf = RowBuffer(np.arange(6.0).reshape(3, 2), np.float64, 1000)
    copy = pickle.loads(pickle.dumps(buf))
    assert copy.capacity == 1000 and len(pickle.dumps(buf)) < 1000
    np.testing.assert_array_equal(copy.view(), buf.view())
    copy.append(np.ones((2, 2)))
    assert len(copy) == 5 and len(buf) == 3
