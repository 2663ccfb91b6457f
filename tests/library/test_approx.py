"""The approximate (Nystroem) kernel path: agreement with exact, determinism, auto switch.

The level-set size limits of :mod:`shiv.kernels.approx` are lowered here so that every
solver of the approximate path runs on a few thousand rows in seconds; the agreement
thresholds are the measured levels on these fixed data sets, not timings.
"""

from __future__ import annotations

import logging
import pickle
import warnings

import numpy as np
import pytest
from sklearn.base import BaseEstimator
from sklearn.exceptions import ConvergenceWarning
from sklearn.kernel_approximation import Nystroem

from shiv.kernels import KernelEngine, KernelEngineReset, fit_standardisation
from shiv.kernels import approx as approx_mod
from shiv.kernels.engine import DEFAULT_APPROX_THRESHOLD
from shiv.selectors import MMD, SHIV, NoveltyOCSVM


def hog_like(seed: int, n: int, d: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(4, 8))
    latent = centres[rng.integers(0, 4, n)] + 0.7 * rng.normal(size=(n, 8))
    X = np.maximum(latent @ np.abs(rng.normal(size=(8, d))) + 1.5 * rng.normal(size=(n, d)), 0)
    X[:, :5] = 0.0
    return X


class _Labels(BaseEstimator):
    """A fitted 'policy' that predicts stored labels: 0-1 loss marks chosen rows wrong."""

    def __init__(self, wrong: np.ndarray | None = None) -> None:
        self.wrong = wrong

    def fit(self, X, U):
        self.fitted_ = True
        return self

    def predict(self, X):
        return np.zeros(len(X), dtype=int)


@pytest.fixture
def data():
    X = hog_like(5000, 2700, 60)
    U = np.zeros(2000, dtype=int)
    U[np.random.default_rng(5001).choice(2000, 300, replace=False)] = 1
    return X[:2000], U, X[2000:]


@pytest.fixture
def small_limits(monkeypatch):
    """Level sets above 300 rows use Nystroem features (dual up to 600, then decomposed)."""
    monkeypatch.setattr(approx_mod, "EXACT_MAX_ROWS", 300)
    monkeypatch.setattr(approx_mod, "DUAL_MAX_ROWS", 600)


SELECTORS = {
    "shiv": lambda e: SHIV(sigma=8.0, sigma_r=8.0, engine=e),
    "novelty": lambda e: NoveltyOCSVM(sigma=8.0, engine=e),
    "mmd": lambda e: MMD(sigma=8.0, engine=e),
}


@pytest.mark.parametrize(
    ("name", "min_agreement"), [("shiv", 0.98), ("novelty", 0.98), ("mmd", 0.99)]
)
def test_approximate_agrees_with_exact_at_the_measured_level(
    data, small_limits, name, min_agreement
):
    X, U, Q = data
    policy = _Labels().fit(X, U)
    exact = SELECTORS[name](KernelEngine(approx="none")).fit(X, U, policy).is_risky(Q)
    engine = KernelEngine(approx="nystroem", n_components=300)
    approx = SELECTORS[name](engine).fit(X, U, policy).is_risky(Q)
    assert engine.approximate_
    assert np.mean(exact == approx) >= min_agreement
    assert abs(exact.mean() - approx.mean()) <= 0.03


def test_solvers_of_the_approximate_path(data, small_limits):
    X, U, _ = data
    engine = KernelEngine(approx="nystroem", n_components=200)
    shiv = SHIV(sigma=8.0, sigma_r=8.0, engine=engine).fit(X, U, _Labels().fit(X, U))
    assert shiv.g_s_.solver == "working_set"  # 1,700 rows > 600, nu k = 170 <= 600 / 2
    assert shiv.g_r_.solver == "exact_subset"  # 300 misclassified rows
    wide = NoveltyOCSVM(sigma=8.0, nu=0.5, engine=engine).fit(X, U, _Labels().fit(X, U))
    assert wide.level_set_.solver == "subsample"  # nu k = 1,000 support vectors > 300


def test_working_set_decomposition_solves_the_full_problem(small_limits):
    rng = np.random.default_rng(5002)
    phi = rng.normal(size=(1500, 12))
    ls = approx_mod.fit_approx_level_set(phi, np.arange(1500), 1.0, 0.1, seed=0)
    assert ls.solver == "working_set"
    direct = approx_mod._dual(phi, 0.1, ls.tol)
    np.testing.assert_allclose(phi @ ls.coef + ls.intercept, phi @ direct[1] + direct[2], atol=2e-3)


def test_approximate_path_is_deterministic_for_a_seed(data, small_limits):
    X, U, Q = data
    policy = _Labels().fit(X, U)

    def run(seed):
        engine = KernelEngine(approx="nystroem", n_components=150, approx_seed=seed)
        shiv = SHIV(sigma=8.0, sigma_r=8.0, engine=engine).fit(X, U, policy)
        return shiv.is_risky(Q), engine.features(8.0)

    (r1, f1), (r2, f2), (_, f3) = run(7), run(7), run(8)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_array_equal(f1, f2)
    assert not np.array_equal(f1, f3)


def test_a_nystroem_engine_that_has_scored_states_pickles_and_scores_the_same(data, small_limits):
    """The learner's checkpoint pickles the run's kernel engine, last query included."""
    X, U, Q = data
    policy = _Labels().fit(X, U)
    engine = KernelEngine(approx="nystroem", n_components=150, approx_seed=7)
    shiv = SHIV(sigma=8.0, sigma_r=8.0, engine=engine).fit(X, U, policy)
    before = shiv.score(Q)
    copy = pickle.loads(pickle.dumps(shiv))
    np.testing.assert_array_equal(copy.score(Q), before)


def test_features_are_sklearns_nystroem_on_the_standardised_rows():
    X = hog_like(5003, 400, 30)
    weights = np.random.default_rng(5004).integers(1, 5, 30).astype(float)
    engine = KernelEngine(
        approx="nystroem", n_components=50, approx_seed=3, feature_weights=weights, min_scale=0.5
    ).fit(X)
    mean, scale = fit_standardisation(X, 0.5, weights)
    np.testing.assert_allclose(engine.scale_, scale, rtol=1e-12)
    Z = (X - mean) / scale
    landmarks = np.random.RandomState(3).permutation(400)[:50]
    nys = Nystroem(gamma=1 / (2 * 4.0**2), n_components=50, random_state=3).fit(Z[landmarks])
    np.testing.assert_allclose(engine.features(4.0), nys.transform(Z), atol=1e-8)


def test_growth_appends_rows_and_refit_follows_the_current_scale():
    X = hog_like(5005, 900, 20)
    frozen = KernelEngine(approx="nystroem", n_components=100, standardise="frozen").fit(X[:400])
    frozen.fit(X[:700])
    assert frozen.stats_["train_rows_computed"] == 700  # 400 + the 300 new rows only
    scratch = KernelEngine(approx="nystroem", n_components=100, standardise="frozen").fit(X[:400])
    np.testing.assert_allclose(frozen.store_.sqdist[:400], scratch.store_.sqdist, atol=1e-9)
    frozen.fit(X[:900])  # D more than doubled since the landmarks were drawn: drawn anew
    assert frozen.store_.recomputes == 2
    refit = KernelEngine(approx="nystroem", n_components=100).fit(X[:400])
    generation = refit.generation_
    refit.fit(X)
    np.testing.assert_allclose(refit.scale_, fit_standardisation(X)[1], rtol=1e-10)
    assert refit.generation_ > generation and refit.n_rows == 900
    with pytest.warns(KernelEngineReset):
        refit.fit(hog_like(5006, 300, 20))


def test_auto_switches_above_the_threshold_once_and_logs_it(caplog):
    X = hog_like(5007, 700, 15)
    engine = KernelEngine(approx_threshold=500, n_components=64)
    with caplog.at_level(logging.INFO, logger="shiv.kernels.engine"):
        engine.fit(X[:500])
        assert not engine.approximate_
        engine.fit(X[:600])
        assert engine.approximate_ and engine.n_rows == 600
        engine.fit(X)
        engine.fit(X[:400])  # a prefix of approximately held data stays approximate
    assert engine.approximate_
    lines = [r for r in caplog.records if "switching" in r.getMessage()]
    assert len(lines) == 1 and "approx_threshold=500" in lines[0].getMessage()
    with pytest.raises(RuntimeError, match="exact path only"):
        _ = engine.sqdist_


def test_paper_scale_stays_exact_by_default():
    assert DEFAULT_APPROX_THRESHOLD > 5500  # the paper's largest D
    engine = KernelEngine().fit(hog_like(5008, 300, 10))
    assert engine.approx == "auto" and not engine.approximate_


def test_fitting_never_modifies_the_callers_data(data, small_limits):
    X, U, Q = data
    X_before, Q_before = X.copy(), Q.copy()
    engine = KernelEngine(approx="nystroem", n_components=100, feature_weights=None)
    SHIV(sigma=8.0, sigma_r=8.0, engine=engine).fit(X, U, _Labels().fit(X, U)).is_risky(Q)
    np.testing.assert_array_equal(X, X_before)
    np.testing.assert_array_equal(Q, Q_before)


def test_exact_max_rows_zero_puts_every_level_set_on_the_features(data):
    X, U, Q = data
    policy = _Labels().fit(X, U)
    default = KernelEngine(approx="nystroem", n_components=200)
    forced = KernelEngine(approx="nystroem", n_components=200, exact_max_rows=0)
    a = SHIV(sigma=8.0, sigma_r=8.0, engine=default).fit(X, U, policy)
    b = SHIV(sigma=8.0, sigma_r=8.0, engine=forced).fit(X, U, policy)
    # 2,000 rows: within EXACT_MAX_ROWS, so the default solves both sets exactly
    assert (a.g_s_.solver, a.g_r_.solver) == ("exact_subset", "exact_subset")
    assert (b.g_s_.solver, b.g_r_.solver) == ("dual", "dual")
    assert np.mean(a.is_risky(Q) == b.is_risky(Q)) >= 0.95
    with pytest.raises(ValueError, match="exact_max_rows"):
        KernelEngine(approx="nystroem", exact_max_rows=-1).fit(X)


def _working_set_problem() -> np.ndarray:
    """Features whose first working set (seed 0, 600 of 1,500 rows) leaves hundreds of
    KKT violators outside: the rows outside it lie lower along the data's mean direction."""
    k = 1500
    phi = np.random.default_rng(5003).normal(size=(k, 12))
    phi[:, 0] += 5.0
    outside = np.ones(k, dtype=bool)
    outside[np.random.RandomState(0).permutation(k)[:600]] = False
    phi[outside, 0] -= 3.0
    return phi


def test_an_unconverged_working_set_warns_naming_its_rounds(small_limits, monkeypatch):
    phi = _working_set_problem()
    monkeypatch.setattr(approx_mod, "WORKING_SET_ROUNDS", 1)
    with pytest.warns(ConvergenceWarning, match=r"did not converge in 1 rounds: \d+ rows"):
        ls = approx_mod.fit_approx_level_set(phi, np.arange(1500), 1.0, 0.1, seed=0)
    assert ls.solver == "working_set"


def test_a_converged_working_set_does_not_warn_and_solves_the_full_problem(small_limits):
    phi = _working_set_problem()
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        ls = approx_mod.fit_approx_level_set(phi, np.arange(1500), 1.0, 0.1, seed=0)
    direct = approx_mod._dual(phi, 0.1, ls.tol)
    np.testing.assert_allclose(phi @ ls.coef + ls.intercept, phi @ direct[1] + direct[2], atol=2e-3)
