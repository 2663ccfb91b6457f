"""One-class SVM level sets (paper Sec. IV, Eq. 3) fitted on the engine's cached distances.

Fitting ``sklearn.svm.OneClassSVM(kernel='precomputed', nu=nu)`` on the Gram sub-matrix
exp(-D2 / (2 sigma^2)) of some rows of D gives the same model as
``OneClassSVM(kernel='rbf', gamma=1 / (2 sigma^2), nu=nu)`` on those standardised rows,
without libsvm recomputing d-dimensional inner products for every kernel evaluation.
Scoring uses only the support vectors' columns of the cached query distances.

On an engine holding D on the Nystroem path (``engine.approximate_``), ``fit_level_set``
returns an :class:`shiv.kernels.approx.ApproxLevelSet` instead: the same nu and band, in
the explicit feature space (see :mod:`shiv.kernels.approx`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.svm import OneClassSVM

from shiv.kernels.approx import (
    EXACT_MAX_ROWS,
    ApproxLevelSet,
    SubsetLevelSet,
    fit_approx_level_set,
    fit_subset_level_set,
    three_valued,
)
from shiv.kernels.engine import KernelEngine, rbf_from_sqdist

DEFAULT_TOL = 1e-3


def solver_tol(nu: float, n: int) -> float:
    """libsvm stopping tolerance for a one-class SVM with ``nu`` on ``n`` points.

    libsvm's one-class dual has sum(alpha) = nu * n, so its gradients, rho and decision
    values all scale with nu * n; its absolute tolerance (sklearn default 1e-3) is then
    loose when nu * n < 1, e.g. SHIV's g_r with nu_r = 1e-3 on a few dozen points stops
    with training points 20 % of rho outside. Scaling the tolerance by min(1, nu * n)
    keeps the relative accuracy of the default; for nu * n >= 1 it *is* the default.
    """
    return DEFAULT_TOL * min(1.0, nu * n)


@dataclass(frozen=True)
class LevelSet:
    """A fitted one-class SVM on rows ``rows`` of a :class:`KernelEngine`.

    ``decision`` is g's argument in Eq. 3's decision function sgn(sum_i alpha_i k(x_i, x) - rho)
    (what sklearn's ``decision_function`` returns); ``membership`` turns it into the paper's
    three-valued g(x): 1 strictly inside the super-level set, 0 on the level set, -1
    strictly outside. "On the level set" means within the solver tolerance of 0: the
    support vectors with 0 < alpha_i < 1 sit there by the KKT conditions, up to that
    accuracy, so a sign there would be solver noise.
    """

    rows: np.ndarray
    support_rows: np.ndarray
    dual_coef: np.ndarray
    intercept: float
    sigma: float
    nu: float
    tol: float

    def decision(self, sqdist_to_rows: np.ndarray) -> np.ndarray:
        """Decision values (m,) from squared distances (m, >= max(rows) + 1) to engine rows."""
        K = rbf_from_sqdist(sqdist_to_rows[:, self.support_rows], self.sigma)
        return K @ self.dual_coef + self.intercept

    def membership(self, sqdist_to_rows: np.ndarray) -> np.ndarray:
        """The paper's g(x) in {1, 0, -1} (int8) for each query row."""
        return three_valued(self.decision(sqdist_to_rows), self.tol)


def fit_level_set(
    engine: KernelEngine, rows: np.ndarray, sigma: float, nu: float
) -> LevelSet | ApproxLevelSet | SubsetLevelSet:
    """Fit ``OneClassSVM(kernel='precomputed', nu=nu, tol=solver_tol(nu, len(rows)))``.

    ``rows`` are indices into the engine's held rows (non-empty). With a single row the
    solution is alpha = nu, rho = nu: the decision nu * (k(x, x_1) - 1) is 0 at x_1 and
    negative everywhere else (so sklearn's own ``predict`` calls every state an outlier).
    With the solver band of :meth:`LevelSet.membership` (|decision| <= tol = 1e-3 * nu) the
    level set is the ball ||z - z_1|| <= sigma * sqrt(-2 ln(1 - 1e-3)) ~ 0.045 sigma around
    the standardised point and nothing is strictly inside.

    On the Nystroem path: at most the engine's ``exact_max_rows`` rows (None:
    ``EXACT_MAX_ROWS``) are solved exactly on their standardised rows
    (:func:`shiv.kernels.approx.fit_subset_level_set`); more with
    :func:`shiv.kernels.approx.fit_approx_level_set` on the rows' Nystroem features, seeded
    with the engine's ``approx_seed``. ``exact_max_rows=0`` puts every level set on the
    Nystroem features (to measure the approximation where exact is feasible).
    """
    rows = np.asarray(rows, dtype=np.intp)
    if rows.ndim != 1 or rows.size == 0:
        raise ValueError(f"rows must be a non-empty 1-D index array, got shape {rows.shape}")
    if engine.approximate_:
        limit = EXACT_MAX_ROWS if engine.exact_max_rows is None else engine.exact_max_rows
        if rows.size <= limit:
            return fit_subset_level_set(engine.standardised_rows(rows), rows, sigma, nu)
        return fit_approx_level_set(
            lambda idx: engine.features(sigma, rows[idx]), rows, sigma, nu, seed=engine.approx_seed
        )
    tol = solver_tol(nu, rows.size)
    gram = rbf_from_sqdist(engine.sqdist_[np.ix_(rows, rows)], sigma)
    model = OneClassSVM(kernel="precomputed", nu=nu, tol=tol).fit(gram)
    return LevelSet(
        rows=rows,
        support_rows=rows[model.support_],
        dual_coef=np.asarray(model.dual_coef_[0], dtype=np.float64),
        intercept=float(model.intercept_[0]),
        sigma=float(sigma),
        nu=float(nu),
        tol=tol,
    )
