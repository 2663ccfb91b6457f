"""SHIV's decisions equal a plain implementation of paper Sec. IV on a fixed data set.

The reference below is written from the paper alone, with scikit-learn's own pieces:
features standardised on D (``StandardScaler``, as the authors' code does before every
kernel), Eq. 4's labels from the policy's surrogate loss (0-1 loss with eps = 0 for a
classifier, the L2 error with eps = its median over D for a regressor, Sec. VI-A.2), one
``OneClassSVM(kernel="rbf")`` on the safe states and one on the misclassified ones, and
Eq. 5: safe iff strictly inside g_s and strictly outside g_r. "Strictly" is one solver
tolerance away from the level set, with libsvm's default tolerance 1e-3 scaled by
min(1, nu n) (the one-class dual's decision values scale with nu n, so the default is
loose for g_r's nu_r = 1e-3 on a few dozen states).
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import is_classifier
from sklearn.kernel_ridge import KernelRidge
from sklearn.preprocessing import StandardScaler
from sklearn.svm import LinearSVC, OneClassSVM

from shiv import SHIV


def reference_is_risky(policy, X, U, queries, sigma, sigma_r, nu=0.1, nu_r=1e-3):
    """Eq. 4-5 with two scikit-learn one-class SVMs on StandardScaler'd features."""
    scaler = StandardScaler().fit(X)
    Z, Zq = scaler.transform(X), scaler.transform(queries)
    predicted = policy.predict(X)
    if is_classifier(policy):
        loss, eps = (predicted != U).astype(float), 0.0
    else:
        loss = np.linalg.norm(predicted - U, axis=1)
        eps = np.median(loss)

    def decision(rows, bandwidth, nu_):
        tol = 1e-3 * min(1.0, nu_ * len(rows))
        ocsvm = OneClassSVM(kernel="rbf", gamma=1 / (2 * bandwidth**2), nu=nu_, tol=tol)
        return ocsvm.fit(rows).decision_function(Zq), tol

    g_s, tol_s = decision(Z[loss <= eps], sigma, nu)
    g_r, tol_r = decision(Z[loss > eps], sigma_r, nu_r)
    return ~((g_s > tol_s) & (g_r < -tol_r))


def classification_data():
    """Two classes split by a line, a noisy band around it and a pocket of flipped labels
    inside class 1, so that the linear policy errs in two places; queries on a grid."""
    rng = np.random.default_rng(11)
    X = rng.uniform(-3, 3, size=(300, 2))
    U = (X[:, 0] > 0).astype(int)
    band = np.abs(X[:, 0]) < 0.4
    U[band] = rng.integers(0, 2, band.sum())
    pocket = np.linalg.norm(X - [1.5, 1.0], axis=1) < 0.4
    U[pocket] = 0
    grid = np.stack(np.meshgrid(np.linspace(-5, 5, 25), np.linspace(-5, 5, 25)), -1)
    return X, U, LinearSVC(random_state=0).fit(X, U), grid.reshape(-1, 2)


def regression_data():
    """Controls u = f(x) plus noise in 3-D, a kernel ridge policy, and random queries."""
    rng = np.random.default_rng(12)
    X = rng.normal(size=(250, 3)) * [1.0, 2.0, 0.5]
    U = np.c_[np.sin(X[:, 0]) + X[:, 2], X[:, 1] ** 2 / 4] + rng.normal(0, 0.2, (250, 2))
    queries = rng.normal(size=(500, 3)) * [1.5, 3.0, 0.75]
    return X, U, KernelRidge(kernel="rbf", alpha=0.1).fit(X, U), queries


@pytest.mark.parametrize(
    ("data", "sigma", "sigma_r"), [(classification_data, 1.0, 0.5), (regression_data, 1.5, 1.0)]
)
def test_shiv_decides_as_the_paper_reference(data, sigma, sigma_r):
    X, U, policy, queries = data()
    shiv = SHIV(sigma=sigma, sigma_r=sigma_r).fit(X, U, policy)
    expected = reference_is_risky(policy, X, U, queries, sigma, sigma_r)
    np.testing.assert_array_equal(shiv.is_risky(queries), expected)
    # The data set exercises both halves of Eq. 5: some states are novel, some safe, and
    # some are flagged by the carve-out alone (inside g_s but not outside g_r).
    explained = shiv.explain(queries)
    assert 0.1 < expected.mean() < 0.9
    assert explained["inside_g_r"].sum() > 0 and explained["outside_g_s"].sum() > 0
    assert 0 < (shiv.labels_ == -1).sum() < len(X)
