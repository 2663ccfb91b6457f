"""scikit-learn's estimator checks: GramLinearSVC passes all of them; the selectors pass the
ones that apply, and the conventions the others cover are tested here directly.

A selector is not a predictor: its ``fit`` is ``fit(X, U, policy)`` (it learns from
D = (X, U) and the policy already fitted on D, paper Sec. V Step 2) and it answers
``is_risky(X)``, which no scikit-learn check knows. Every check that calls ``fit(X, y)`` is
therefore marked expected to fail, with that reason, and strictly: a check that starts
passing fails the test until it loses its mark. The conventions those checks guard (fit
returns self, learned attributes end in ``_``, parameters untouched by fit,
``check_is_fitted``, input validation, determinism, pickling, row-by-row decisions) are
asserted below on real fits.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.svm import LinearSVC
from sklearn.utils.estimator_checks import check_estimator, parametrize_with_checks
from sklearn.utils.validation import check_is_fitted

from shiv.policies.gram_svm import GramLinearSVC
from shiv.selectors import (
    MMD,
    SHIV,
    AskAlways,
    Confidence,
    EnsembleVariance,
    NearestNeighbourDistance,
    NoveltyOCSVM,
    QueryByCommittee,
    QuerySelector,
    RandomQuery,
    SafetyClassifier,
)

#: One instance of every selector, with bandwidths suited to the 2-D toy data below.
SELECTORS: dict[str, Callable[[], QuerySelector]] = {
    "AskAlways": AskAlways,
    "SHIV": lambda: SHIV(sigma=1.0, sigma_r=0.5),
    "NoveltyOCSVM": lambda: NoveltyOCSVM(sigma=1.0),
    "MMD": lambda: MMD(sigma=1.0),
    "Confidence": Confidence,
    "QueryByCommittee": lambda: QueryByCommittee(random_state=0),
    "RandomQuery": lambda: RandomQuery(rate=0.3, random_state=0),
    "EnsembleVariance": lambda: EnsembleVariance(target_rate=0.05, random_state=0),
    "SafetyClassifier": lambda: SafetyClassifier(random_state=0),
    "NearestNeighbourDistance": NearestNeighbourDistance,
}

_NEEDS_POLICY = (
    "calls fit(X, y), but a selector's fit is fit(X, U, policy): it learns from D and the "
    "policy fitted on D (paper Sec. V, Step 2); the convention this check guards is tested "
    "directly in tests/library/test_estimator_checks.py"
)

#: The checks that call ``fit(X, y)``; every other check of scikit-learn's suite passes
#: (check_array_api_input skips itself unless SCIPY_ARRAY_API is set).
CHECKS_THAT_CALL_FIT = (
    "check_complex_data",
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_dtype_object",
    "check_estimator_sparse_array",
    "check_estimator_sparse_matrix",
    "check_estimator_sparse_tag",
    "check_estimators_dtypes",
    "check_estimators_empty_data_messages",
    "check_estimators_fit_returns_self",
    "check_estimators_nan_inf",
    "check_estimators_overwrite_params",
    "check_estimators_pickle",
    "check_f_contiguous_array_estimator",
    "check_fit1d",
    "check_fit2d_1feature",
    "check_fit2d_1sample",
    "check_fit2d_predict1d",
    "check_fit_check_is_fitted",
    "check_fit_idempotent",
    "check_fit_score_takes_y",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_pipeline_consistency",
    "check_positive_only_tag_during_fit",
    "check_readonly_memmap_input",
)


@parametrize_with_checks([GramLinearSVC()])
def test_gram_linear_svc_passes_every_estimator_check(estimator, check):
    check(estimator)


@pytest.mark.parametrize("name", sorted(SELECTORS))
def test_selectors_pass_every_estimator_check_that_does_not_call_fit_x_y(name):
    """Run through ``check_estimator`` rather than one test per check: a failing check is
    expensive to report and 28 x 10 of them fail by design."""
    results = check_estimator(
        SELECTORS[name](),
        expected_failed_checks=dict.fromkeys(CHECKS_THAT_CALL_FIT, _NEEDS_POLICY),
        on_fail=None,
        on_skip=None,
    )
    status = {result["check_name"]: result["status"] for result in results}
    failed = {r["check_name"]: repr(r["exception"]) for r in results if r["status"] == "failed"}
    assert not failed, failed
    not_failing = [c for c in CHECKS_THAT_CALL_FIT if status.get(c) != "xfail"]
    assert not not_failing, f"passing or no longer in scikit-learn, unmark: {not_failing}"
    passed = {check for check, outcome in status.items() if outcome == "passed"}
    assert {"check_no_attributes_set_in_init", "check_get_params_invariance"} <= passed
    assert {"check_set_params", "check_estimator_cloneable", "check_estimator_repr"} <= passed


def toy_data(seed: int = 0) -> tuple[np.ndarray, np.ndarray, LinearSVC, np.ndarray]:
    """D: two classes split by x0 = 0 with label noise near the line (so a linear policy
    misclassifies some of D and SHIV's D_r is not empty), the policy, and 90 query states:
    60 reaching beyond D and 30 close to the decision boundary (so that every selector
    but AskAlways flags some and not all of them)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-3, 3, size=(150, 2))
    U = (X[:, 0] > 0).astype(int)
    band = np.abs(X[:, 0]) < 0.5
    U[band] = rng.integers(0, 2, band.sum())
    policy = LinearSVC(random_state=0).fit(X, U)
    beyond = rng.uniform(-6, 6, size=(60, 2))
    near_boundary = np.c_[rng.uniform(-0.3, 0.3, 30), rng.uniform(-3, 3, 30)]
    return X, U, policy, np.vstack([beyond, near_boundary])


@pytest.fixture(params=sorted(SELECTORS))
def make_selector(request) -> Callable[[], QuerySelector]:
    return SELECTORS[request.param]


def test_fit_returns_self_learns_only_underscored_attributes_and_keeps_params(make_selector):
    X, U, policy, _ = toy_data()
    selector = make_selector()
    params = selector.get_params()
    before = set(vars(selector))
    assert selector.fit(X, U, policy) is selector
    learned = set(vars(selector)) - before
    assert learned, "fit learned nothing"
    assert all(name.endswith("_") or name.startswith("_") for name in learned), learned
    assert selector.get_params() == params


def test_not_fitted_until_fit(make_selector):
    X, U, policy, queries = toy_data()
    selector = make_selector()
    with pytest.raises(NotFittedError):
        check_is_fitted(selector)
    with pytest.raises(NotFittedError):
        selector.is_risky(queries)
    check_is_fitted(selector.fit(X, U, policy))


def test_get_params_set_params_and_clone_round_trip(make_selector):
    selector = make_selector()
    params = selector.get_params()
    assert clone(selector).get_params() == params
    assert type(selector)(**params).get_params() == params
    assert selector.set_params(**params) is selector and selector.get_params() == params
    marker = object()
    for name in params:
        assert clone(selector).set_params(**{name: marker}).get_params()[name] is marker


def test_fit_validates_states_and_scoring_checks_the_feature_count(make_selector):
    X, U, policy, queries = toy_data()
    with_nan = X.copy()
    with_nan[3, 1] = np.nan
    for bad, match in ((with_nan, "NaN"), (X[:0], "non-empty"), (X[:, 0], "2-D")):
        with pytest.raises(ValueError, match=match):
            make_selector().fit(bad, U[: len(bad)], policy)
    fitted = make_selector().fit(X, U, policy)
    with pytest.raises(ValueError, match="features"):
        fitted.is_risky(np.c_[queries, queries])


def test_decisions_are_deterministic_and_survive_pickling(make_selector):
    X, U, policy, queries = toy_data()
    risky = make_selector().fit(X, U, policy).is_risky(queries)
    assert risky.dtype == bool and risky.shape == (len(queries),)
    again = make_selector().fit(X, U, policy)
    np.testing.assert_array_equal(again.is_risky(queries), risky)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(again)).is_risky(queries), risky)


@pytest.mark.parametrize("name", sorted(set(SELECTORS) - {"RandomQuery"}))
def test_refit_on_the_same_data_is_idempotent(name):
    X, U, policy, queries = toy_data()
    selector = SELECTORS[name]().fit(X, U, policy)
    risky = selector.is_risky(queries)
    np.testing.assert_array_equal(selector.fit(X, U, policy).is_risky(queries), risky)


def test_random_control_refit_draws_the_next_iteration():
    """RandomQuery is not idempotent by design: each fit prepares the next iteration."""
    X, U, policy, queries = toy_data()
    selector = SELECTORS["RandomQuery"]().fit(X, U, policy)
    first = selector.is_risky(queries)
    second = selector.fit(X, U, policy).is_risky(queries)
    assert selector.iteration_ == 1 and first.sum() == second.sum() == 27
    assert not np.array_equal(first, second)


@pytest.mark.parametrize("name", sorted(set(SELECTORS) - {"RandomQuery"}))
def test_each_state_is_decided_on_its_own(name):
    """scikit-learn's subset and sample-order invariance, for ``is_risky``."""
    X, U, policy, queries = toy_data()
    selector = SELECTORS[name]().fit(X, U, policy)
    risky = selector.is_risky(queries)
    assert 0 < risky.sum() < len(risky) or name == "AskAlways"
    order = np.random.default_rng(1).permutation(len(queries))
    np.testing.assert_array_equal(selector.is_risky(queries[order]), risky[order])
    for rows in np.array_split(np.arange(len(queries)), 4):
        np.testing.assert_array_equal(selector.is_risky(queries[rows]), risky[rows])
