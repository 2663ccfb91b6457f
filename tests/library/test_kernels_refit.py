"""The kernel engine with the standardisation refitted on the current D (the authors' code):
the same level sets as scikit-learn on StandardScaler of D, the scale changed only by a
new D, no stale distances, prefix fits and floors."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from kernel_data import brute_sqdist, hog_like
from sklearn.base import BaseEstimator
from sklearn.preprocessing import StandardScaler
from sklearn.svm import OneClassSVM

from shiv.kernels import (
    KernelEngine,
    KernelEngineReset,
    fit_level_set,
    fit_standardisation,
)


def scaler_reference(D: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """``StandardScaler`` on D with the scale floored the engine's way: max(scale_, floor)."""
    scaler = StandardScaler().fit(D)
    return scaler.mean_, np.maximum(scaler.scale_, floor)


def near_constant_d0(seed: int, n: int, d: int) -> np.ndarray:
    """HOG-like rows whose first block of columns barely moves in the first 60 rows (D0)."""
    X = hog_like(seed, n, d)
    rng = np.random.default_rng(seed + 100)
    X[:60, 20:26] = 3.0 + 1e-3 * rng.normal(size=(60, 6))
    X[60:, 20:26] = 3.0 + rng.normal(size=(n - 60, 6))
    return X


class _Fitted(BaseEstimator):
    """A fitted do-nothing policy: the novelty selector ignores it."""

    def fit(self, X, y):
        self.fitted_ = True
        return self

    def predict(self, X):
        return np.zeros(len(X))


@pytest.mark.parametrize("floor", [0.0, 0.5])
def test_refit_ocsvm_equals_sklearn_on_standard_scaler_of_the_current_D(floor):
    """Over a growing D, decisions equal OneClassSVM(rbf) on StandardScaler(D) (floored)."""
    from shiv.selectors import NoveltyOCSVM

    X = near_constant_d0(4, 400, 300)
    queries = 1.1 * X[300:]
    engine = KernelEngine(min_scale=floor)
    novelty = NoveltyOCSVM(sigma=1.0, engine=engine)
    sigma = None
    for n in (60, 120, 200, 300):
        D = X[:n]
        engine.fit(D)
        mean, scale = scaler_reference(D, floor)
        np.testing.assert_allclose(engine.scale_, scale, rtol=1e-12)
        Z, Zq = (D - mean) / scale, (queries - mean) / scale
        if sigma is None:
            sigma = float(np.sqrt(np.median(brute_sqdist(Z, Z)) / 2))
        level_set = fit_level_set(engine, np.arange(n), sigma, nu=0.1)
        rbf = OneClassSVM(kernel="rbf", gamma=1 / (2 * sigma**2), nu=0.1).fit(Z)
        for sqdist, rows in ((engine.sqdist_, Z), (engine.query_sqdist(queries), Zq)):
            np.testing.assert_allclose(
                level_set.decision(sqdist), rbf.decision_function(rows), atol=1e-9
            )
        novelty.set_params(sigma=sigma).fit(D, np.zeros(n), _Fitted().fit(D, None))
        np.testing.assert_array_equal(
            novelty.is_risky(queries), rbf.decision_function(Zq) <= level_set.tol
        )
    assert engine.stats_["rescales"] == 3
    assert engine.generation_ == 4


def test_refit_changes_the_scale_where_frozen_keeps_d0s(small):
    frozen = KernelEngine(standardise="frozen").fit(small[:30])
    refit = KernelEngine().fit(small[:30])
    np.testing.assert_array_equal(frozen.scale_, refit.scale_)
    frozen.fit(small)
    refit.fit(small)
    np.testing.assert_array_equal(frozen.scale_, fit_standardisation(small[:30])[1])
    np.testing.assert_array_equal(refit.scale_, fit_standardisation(small)[1])
    assert frozen.generation_ == 1 and refit.generation_ == 2
    Z = refit.transform(small)
    np.testing.assert_allclose(refit.sqdist_, brute_sqdist(Z, Z), atol=1e-9)


def test_refit_growth_does_not_warn_and_refuses_stale_selectors(small):
    import warnings

    from shiv.selectors import NoveltyOCSVM

    engine = KernelEngine()
    novelty = NoveltyOCSVM(sigma=1.0, engine=engine).fit(
        small[:50], np.zeros(50), _Fitted().fit(small[:50], None)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", KernelEngineReset)
        engine.fit(small[:90])
    with pytest.raises(RuntimeError, match="refit"):
        novelty.is_risky(small[:3])
    novelty.fit(small[:90], np.zeros(90), _Fitted().fit(small[:90], None))
    assert novelty.is_risky(small[:3]).shape == (3,)


def test_refit_never_serves_query_distances_of_an_old_scale(small):
    engine = KernelEngine().fit(small[:50])
    Q = small[100:] * 1.1
    engine.query_sqdist(Q)
    old_scale = engine.scale_.copy()
    engine.fit(small[:90])
    assert not np.array_equal(engine.scale_, old_scale)
    again = engine.query_sqdist(Q)
    expected = brute_sqdist(engine.transform(Q), engine.transform(small[:90]))
    np.testing.assert_allclose(again, expected, atol=1e-9)
    assert engine.stats_["query_rows_reused"] == 0
    assert engine.stats_["query_rows_computed"] == 2 * len(Q)
    # scored states appended to D: their cached distances are stale, so recomputed
    grown = np.vstack([small[:90], Q[::2]])
    engine.fit(grown)
    assert engine.stats_["train_rows_reused"] == 0
    Z = engine.transform(grown)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)
    np.testing.assert_allclose(
        engine.query_sqdist(Q), brute_sqdist(engine.transform(Q), Z), atol=1e-9
    )


def test_refit_on_an_unchanged_D_computes_nothing(small):
    Q = small[:10] + 0.3
    engine = KernelEngine().fit(small)
    engine.query_sqdist(Q)
    before, generation = dict(engine.stats_), engine.generation_
    engine.fit(small.copy()).fit(np.asfortranarray(small))
    assert engine.stats_ == before and engine.generation_ == generation
    engine.query_sqdist(Q)
    assert engine.stats_["query_rows_reused"] == len(Q)


def test_refit_with_a_binding_floor_grows_incrementally(small):
    """A floor above every std keeps the scale bitwise: growth computes only the new rows."""
    engine = KernelEngine(min_scale=100.0).fit(small[:40])
    Q = small[60:80] + 0.01
    engine.query_sqdist(Q)
    grown = np.vstack([small[:90], Q])
    engine.fit(grown)
    assert engine.generation_ == 1 and engine.stats_["rescales"] == 0
    assert engine.stats_["train_rows_computed"] == 90
    assert engine.stats_["train_rows_reused"] == len(Q)
    np.testing.assert_array_equal(engine.scale_, np.full(6, 100.0))
    Z = engine.transform(grown)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)


def test_refit_prefix_fit_restandardises_on_the_prefix(small):
    engine = KernelEngine().fit(small)
    engine.fit(small[:30])
    assert engine.n_rows == 30 and engine.generation_ == 2
    np.testing.assert_array_equal(engine.scale_, fit_standardisation(small[:30])[1])
    Z = engine.transform(small[:30])
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)
    capacity = engine.capacity
    engine.fit(small)
    assert engine.capacity == capacity  # buffers rewritten in place


@pytest.mark.parametrize("mode", ["frozen", "refit"])
def test_float32_follows_the_scale_of_each_mode(small, mode):
    engine32 = KernelEngine(dtype="float32", standardise=mode).fit(small[:40]).fit(small)
    engine64 = KernelEngine(standardise=mode).fit(small[:40]).fit(small)
    assert engine32.sqdist_.dtype == np.float32
    np.testing.assert_allclose(engine32.sqdist_, engine64.sqdist_, rtol=1e-4, atol=1e-3)
    assert engine32.nbytes == engine32.transform(small).nbytes + 120 * 4 + 120 * 120 * 4


def test_standardise_and_floor_validation(small):
    with pytest.raises(ValueError, match="standardise"):
        KernelEngine(standardise="once").fit(small)
    with pytest.raises(ValueError, match="min_scale"):
        KernelEngine(min_scale=-1.0).fit(small)
    with pytest.raises(ValueError, match="min_scale"):
        KernelEngine(min_scale=np.ones(3)).fit(small)
    floors = np.array([0.0, 0.0, 0.5, 0.0, 2.0, 0.0])
    _, scale = fit_standardisation(small, min_scale=floors)
    expected = np.maximum(np.where(np.arange(6) == 4, 1.0, small.std(axis=0)), floors)
    np.testing.assert_allclose(scale, expected)
    assert scale[4] == 2.0  # constant column: max(1, floor)


def test_init_only_stores_its_parameters_and_fit_creates_the_learned_state(small):
    params = set(inspect.signature(KernelEngine).parameters)
    engine = KernelEngine(dtype="float32", approx="none")
    assert set(vars(engine)) == params
    assert engine.n_rows == 0 and engine.nbytes == 0 and not engine.approximate_
    with pytest.raises(RuntimeError, match="call fit"):
        engine.query(small[:3])
    engine.fit(small[:20])
    assert engine.generation_ == 1 and engine.stats_["train_rows_computed"] == 20
