"""The controller of a fitted policy gives the control ``predict`` gives, state by state."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.kernel_ridge import KernelRidge
from sklearn.linear_model import LogisticRegression
from sklearn.svm import LinearSVC

from shiv.rollout import policy_controller


def _data(n_classes: int, seed: int = 0, n: int = 300, d: int = 40):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y = np.digitize(X[:, 0] + 0.5 * X[:, 1], np.linspace(-1, 1, n_classes - 1))
    return X, y, rng.normal(size=(500, d))


@pytest.mark.parametrize("n_classes", [2, 3, 5])
@pytest.mark.parametrize(
    "make", [lambda: LinearSVC(C=0.01), lambda: LogisticRegression(max_iter=500)]
)
def test_a_linear_classifiers_controls_are_its_predictions(make, n_classes):
    X, y, states = _data(n_classes)
    policy = make().fit(X, y)
    act = policy_controller(policy)
    controls = [act(s) for s in states]
    expected = [policy.predict(s[None, :])[0] for s in states]
    assert controls == expected
    assert [type(c) for c in controls] == [type(e) for e in expected]
    assert len(set(controls)) > 1


def test_states_on_the_boundary_get_predicts_control():
    """A state whose score is exactly 0 goes where ``predict`` sends it (``score > 0``)."""
    X, y, _ = _data(2)
    policy = LinearSVC(C=0.01).fit(X, y)
    w = policy.coef_[0]
    on_boundary = -policy.intercept_[0] * w / (w @ w)
    for state in (on_boundary, np.zeros_like(w)):
        assert policy_controller(policy)(state) == policy.predict(state[None, :])[0]


def test_string_classes_are_returned_as_predict_returns_them():
    X, y, states = _data(3)
    names = np.array(["left", "straight", "right"])[y]
    policy = LinearSVC(C=0.01).fit(X, names)
    act = policy_controller(policy)
    assert [act(s) for s in states[:50]] == list(policy.predict(states[:50]))


def test_a_state_with_nan_is_refused_as_predict_refuses_it():
    X, y, states = _data(3)
    act = policy_controller(LinearSVC(C=0.01).fit(X, y))
    state = states[0].copy()
    state[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        act(state)


def test_other_estimators_are_called_through_predict():
    X, y, states = _data(2)
    policy = KernelRidge(kernel="rbf").fit(X, y.astype(float))
    act = policy_controller(policy)
    assert [act(s) for s in states[:20]] == [policy.predict(s[None, :])[0] for s in states[:20]]


@pytest.mark.parametrize("gamma", [None, 0.05, 2.0])
@pytest.mark.parametrize("targets", [1, 3])
def test_an_rbf_kernel_ridges_controls_are_its_predictions_bit_for_bit(gamma, targets):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(400, 12))
    y = rng.normal(size=(400, targets)) if targets > 1 else rng.normal(size=400)
    policy = KernelRidge(kernel="rbf", gamma=gamma, alpha=0.5).fit(X, y)
    act = policy_controller(policy)
    states = np.concatenate([rng.normal(size=(300, 12)), X[:50], 4 * rng.normal(size=(50, 12))])
    for state in states:
        np.testing.assert_array_equal(act(state), policy.predict(state[None, :])[0])


def test_the_kernel_ridge_shortcut_is_taken_only_where_it_applies(monkeypatch):
    """The shortcut does not call predict per state; other kernels do."""
    X, y, states = _data(2)
    rbf = KernelRidge(kernel="rbf").fit(X, y.astype(float))
    laplacian = KernelRidge(kernel="laplacian").fit(X, y.astype(float))
    act_rbf, act_laplacian = policy_controller(rbf), policy_controller(laplacian)
    calls = []
    monkeypatch.setattr(KernelRidge, "predict", lambda self, X: calls.append(1) or [0.0])
    act_rbf(states[0])
    assert calls == []
    act_laplacian(states[0])
    assert calls == [1]


def test_a_scikit_learn_that_computes_otherwise_gets_predict(monkeypatch):
    """If predict's values differ from the shortcut's on the probe states, predict is used."""
    X, y, states = _data(2)
    policy = KernelRidge(kernel="rbf").fit(X, y.astype(float))
    original = KernelRidge.predict
    monkeypatch.setattr(KernelRidge, "predict", lambda self, X: original(self, X) + 1e-12)
    act = policy_controller(policy)
    assert act(states[0]) == policy.predict(states[0][None, :])[0]
