"""Why a selector asked: flag reasons, SHIV's eps rules and carve-out, the random
control, and the diagnostic columns a run writes."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.kernel_ridge import KernelRidge
from test_selectors import fig2_toy, separable

from shiv.app.config import ConfigError
from shiv.app.validation import validate
from shiv.selectors import (
    MMD,
    SHIV,
    AskAlways,
    Confidence,
    NoveltyOCSVM,
    QueryByCommittee,
    RandomQuery,
)
from shiv.selectors.shiv_selector import allowable_loss, parse_eps


def regression_data(seed: int = 4, n: int = 150):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 3))
    U = np.sin(X[:, 0]) + 0.3 * rng.normal(size=n)
    return X, U, KernelRidge(kernel="rbf", alpha=1.0).fit(X, U)


def test_shiv_reasons_split_its_queries_by_the_half_of_eq5_that_flagged_them():
    X, U, policy, novel, beside = fig2_toy(0)
    shiv = SHIV(sigma=1.0, sigma_r=0.5).fit(X, U, policy)
    states = np.vstack([novel, beside, X[:50]])
    reasons = shiv.explain(states)
    assert set(reasons) == {"outside_g_s", "inside_g_r", "both"}
    stacked = np.stack(list(reasons.values()))
    assert (stacked.sum(axis=0) <= 1).all(), "reasons must be mutually exclusive"
    np.testing.assert_array_equal(stacked.any(axis=0), shiv.is_risky(states))
    g_s, g_r = shiv.level_sets(states)
    assert reasons["outside_g_s"][: len(novel)].all()  # far from D: novel, not carved out
    np.testing.assert_array_equal(reasons["both"], (g_s != 1) & (g_r != -1))
    assert reasons["inside_g_r"][len(novel) : len(novel) + len(beside)].any()


def test_shiv_diagnostics_report_eps_and_the_carve_out_set():
    X, U, policy = regression_data()
    shiv = SHIV(2.0, 1.0).fit(X, U, policy)
    facts = shiv.diagnostics()
    errors = np.abs(policy.predict(X) - U)
    assert facts["eps"] == pytest.approx(np.median(errors))
    assert facts["d_r_size"] == int((errors > np.median(errors)).sum())
    assert facts["d_r_fraction"] == pytest.approx(facts["d_r_size"] / len(X))


@pytest.mark.parametrize(
    ("eps", "expected"),
    [
        (None, lambda loss: np.median(loss)),
        ("median", lambda loss: np.median(loss)),
        ("quantile:0.9", lambda loss: np.quantile(loss, 0.9)),
        ("quantile:1", lambda loss: loss.max()),
        (0.45, lambda loss: 0.45),
        (0, lambda loss: 0.0),
    ],
)
def test_eps_rules_for_a_regressor(eps, expected):
    X, U, policy = regression_data()
    loss = np.abs(policy.predict(X) - U)
    shiv = SHIV(2.0, 1.0, eps=eps).fit(X, U, policy)
    assert shiv.eps_ == pytest.approx(expected(loss))
    assert shiv.diagnostics()["d_r_size"] == int((loss > shiv.eps_).sum())


def test_the_paper_rule_is_zero_for_a_classifier_and_the_median_is_literal():
    loss = np.array([0.0, 1.0, 1.0, 1.0])
    assert allowable_loss(None, loss, classifier=True) == 0.0
    assert allowable_loss("median", loss, classifier=True) == 1.0
    X, U, policy, *_ = fig2_toy(1)
    assert SHIV(1.0, 1.0).fit(X, U, policy).eps_ == 0.0


@pytest.mark.parametrize(
    "bad", ["big", "quantile:", "quantile:1.5", "quantile:x", -1, float("inf"), True]
)
def test_bad_eps_names_the_rules(bad):
    with pytest.raises(ValueError, match="median"):
        parse_eps(bad)


def test_authors_code_carve_out_holds_at_most_the_last_state():
    X, U, policy = regression_data()
    loss = np.abs(policy.predict(X) - U)
    last_bad = np.argsort(loss)[-1]
    order = np.r_[np.delete(np.arange(len(X)), last_bad), last_bad]  # worst state last
    shiv = SHIV(2.0, 1.0, carve_out="last_state").fit(X[order], U[order], policy)
    assert shiv.diagnostics()["d_r_size"] == 1 and shiv.labels_[-1] == -1
    assert (shiv.labels_[:-1] == 1).all()
    best_last = np.r_[np.delete(np.arange(len(X)), np.argmin(loss)), np.argmin(loss)]
    none = SHIV(2.0, 1.0, carve_out="last_state").fit(X[best_last], U[best_last], policy)
    assert none.diagnostics()["d_r_size"] == 0 and none.g_r_ is None
    with pytest.raises(ValueError, match="carve_out"):
        SHIV(2.0, 1.0, carve_out="some").fit(X, U, policy)


@pytest.mark.parametrize(
    ("selector", "reason"),
    [
        (AskAlways(), "always"),
        (NoveltyOCSVM(sigma=1.0), "novel"),
        (MMD(sigma=1.0), "novel"),
        (Confidence(), "low_margin"),
        (QueryByCommittee(random_state=0), "disagree"),
        (RandomQuery(rate=0.3, random_state=0), "random"),
    ],
)
def test_single_reason_selectors_explain_with_their_is_risky(selector, reason):
    X, U, policy = separable()
    selector.fit(X, U, policy)
    reasons = selector.explain(X[:40])
    assert list(reasons) == [reason] == list(selector.flag_reasons)
    np.testing.assert_array_equal(reasons[reason], selector.is_risky(X[:40]))


def test_random_query_flags_the_counts_it_is_given_iteration_by_iteration():
    X, U, policy = separable()
    selector = RandomQuery(counts=[5, 0, 12], random_state=3)
    flagged = []
    for k in range(5):
        selector.fit(X[: 100 + k], U[: 100 + k], policy)
        first = selector.is_risky(X[:30])
        np.testing.assert_array_equal(first, selector.is_risky(X[:30]))
        flagged.append(int(first.sum()))
    assert flagged == [5, 0, 12, 12, 12]
    assert selector.fit(X[:50], U[:50], policy).iteration_ == 0  # a smaller D: a new run
    again = RandomQuery(counts=[5, 0, 12], random_state=3).fit(X[:100], U[:100], policy)
    other = RandomQuery(counts=[5, 0, 12], random_state=4).fit(X[:100], U[:100], policy)
    np.testing.assert_array_equal(again.is_risky(X[:30]), selector.is_risky(X[:30]))
    assert not np.array_equal(other.is_risky(X[:30]), again.is_risky(X[:30]))
    assert RandomQuery(counts=[99]).fit(X, U, policy).is_risky(X[:10]).all()
    rate = RandomQuery(rate=0.25, random_state=0).fit(X, U, policy)
    assert rate.is_risky(X[:40]).sum() == 10


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({}, "exactly one"),
        ({"rate": 0.2, "counts": [1]}, "exactly one"),
        ({"rate": 0}, "rate"),
        ({"counts": []}, "counts"),
        ({"counts": [1, -2]}, "counts"),
        ({"counts": [1.5]}, "counts"),
    ],
)
def test_random_query_refuses_bad_parameters(params, match):
    X, U, policy = separable()
    with pytest.raises(ValueError, match=match):
        RandomQuery(**params).fit(X, U, policy)


def test_a_run_writes_why_it_asked_and_the_random_control_matches_it(compose_cfg, tmp_path):
    from shiv.app.run import run

    base = ["domain=needle", "scale=quick", "progress=false", "pictures=false", "seed=2"]
    shiv = run(compose_cfg([*base, "method=shiv"]), output_dir=tmp_path / "shiv" / "seed2")
    labelled = shiv["n_queried"].to_numpy()
    np.testing.assert_array_equal(labelled[:-1], np.diff(shiv["states_labeled"]))
    assert labelled[-1] == 0
    flags = shiv[["flag_outside_g_s", "flag_inside_g_r", "flag_both"]]
    np.testing.assert_allclose(flags.sum(axis=1)[:-1], shiv["query_rate"][:-1])
    assert flags.iloc[-1].isna().all()
    assert (shiv["eps"][:-1] > 0).all() and (shiv["d_r_fraction"][:-1] > 0.4).all()
    csv = pd.read_csv(tmp_path / "shiv" / "seed2" / "results.csv")
    assert {"eps", "d_r_size", "d_r_fraction", "flag_both", "n_queried"} <= set(csv)

    cfg = compose_cfg([*base, "method=random", f"method.match_dir={tmp_path / 'shiv'}"])
    validate(cfg)
    control = run(cfg, output_dir=tmp_path / "random" / "seed2")
    np.testing.assert_array_equal(control["n_queried"], labelled)
    np.testing.assert_array_equal(control["states_labeled"], shiv["states_labeled"])
    assert control["method"].eq("random").all() and control["eps"].isna().all()
    assert str([int(c) for c in labelled[:-1]]) == control["method.counts"].iloc[0]

    missing = compose_cfg([*base, "method=random", f"method.match_dir={tmp_path / 'none'}"])
    with pytest.raises(ConfigError, match="method.match_dir"):
        run(missing, output_dir=tmp_path / "x")


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("method.eps=big", "method.eps"),
        ("method.eps=quantile:2", "method.eps"),
        ("method.eps=-1", "method.eps"),
        ("method.eps=inf", "method.eps"),
        ("method.sigma=inf", "method.sigma"),
        ("method.carve_out=none", "method.carve_out"),
        ("domain.kernel.standardise=sometimes", "domain.kernel.standardise"),
    ],
)
def test_bad_new_keys_fail_validation(compose_cfg, override, key):
    cfg = compose_cfg(["domain=needle", "method=shiv", override])
    with pytest.raises(ConfigError) as err:
        validate(cfg)
    assert str(err.value).startswith(f"{key}=")


@pytest.mark.parametrize(
    "overrides",
    [[], ["method.rate=0.2", "method.counts=[3]"], ["method.rate=1.5"], ["method.counts=[-1]"]],
)
def test_random_method_needs_exactly_one_valid_size(compose_cfg, overrides):
    cfg = compose_cfg(["domain=needle", "method=random", *overrides])
    with pytest.raises(ConfigError, match="method"):
        validate(cfg)


def test_clone_of_a_selector_keeps_sharing_the_runs_kernel_engine():
    from sklearn.base import clone

    from shiv.kernels import KernelEngine

    engine = KernelEngine()
    selector = SHIV(sigma=1.0, sigma_r=1.0, engine=engine)
    assert clone(selector).engine is engine


def test_rounds_need_a_policy_before_selecting_and_matching_labels():
    from shiv.rounds import LearningRounds

    X, U, policy = separable()
    rounds = LearningRounds(policy, AskAlways(), X[:50], U[:50])
    with pytest.raises(RuntimeError, match="fit_policy"):
        rounds.select(X[50:60])
    rounds.fit_policy()
    ask = rounds.select(X[50:60])
    assert list(ask) == list(range(10))
    with pytest.raises(ValueError, match="controls"):
        rounds.aggregate(X[50:60], U[50:55])
    rounds.aggregate(X[50:60], U[50:60])
    assert len(rounds.X) == 60 and len(rounds.U) == 60


def test_surrogate_loss_in_blocks_equals_one_predict(monkeypatch):
    from shiv.policies import losses

    X, U, policy = separable(n=300)
    whole = losses.surrogate_loss(policy, X, U)
    monkeypatch.setattr(losses, "PREDICT_CHUNK", 64)
    np.testing.assert_array_equal(losses.surrogate_loss(policy, X, U), whole)
    Xr, Ur, ridge = regression_data(n=300)
    np.testing.assert_allclose(
        losses.surrogate_loss(ridge, Xr, Ur), np.abs(ridge.predict(Xr) - Ur), rtol=1e-12
    )
