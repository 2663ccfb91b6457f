"""SHIV's risk: novelty plus carved-out misclassified regions (paper Sec. IV, Eq. 4-5)."""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, is_classifier

from shiv.kernels import KernelEngine, LevelSet, fit_level_set
from shiv.selectors._kernel_selector import KernelSelector
from shiv.selectors.base import check_fraction, check_positive, check_training_data
from shiv.selectors.losses import surrogate_loss


class SHIV(KernelSelector):
    """Risky unless inside the safe states' level set and outside the misclassified ones'.

    Eq. 4 labels each training state y_i = +1 if the policy's surrogate loss there is
    <= eps, else -1: 0-1 loss with eps = 0 for a classifier policy, the L2 error
    ||pi(x_i) - u_i|| with eps = its median over D for a regressor (``eps=None``; pass a
    number to override, for either kind). A one-class SVM g_s is fitted on D_s = {y = +1}
    with (nu, sigma) and g_r on D_r = {y = -1} with (nu_r, sigma_r). Eq. 5: x is safe iff
    g_s(x) = 1 (strictly inside) and g_r(x) = -1 (strictly outside); risky otherwise.
    "Strictly" is up to the solver's accuracy (:class:`shiv.kernels.LevelSet`).

    Degenerate sets:

    * D_r empty (the policy fits D perfectly): no carve-out, SHIV = novelty on D_s.
    * D_r a single state x_r: a one-class SVM on one point has decision
      nu_r * (k(x, x_r) - 1): zero at x_r, negative elsewhere. Its level set, up to the
      solver band, is the ball of radius ~0.045 sigma_r (standardised units) around x_r, so
      the hole holds x_r, its duplicates and near-identical states and nothing else.
      Generally with nu_r * |D_r| < 1 (the default nu_r = 1e-3 and |D_r| < 1000) g_r is the
      hard-margin OCSVM: all of D_r lies in or on its level set, the hole is the smallest
      kernel "ball" around D_r, and the states of D_r on its rim count as in it.
    * D_s empty (every training state misclassified): no safe region, every state risky.
    * Duplicate states with conflicting controls: one copy is misclassified, so the state
      lies in g_r's level set and is risky.

    Parameters
    ----------
    sigma, sigma_r : float > 0
        Kernel bandwidths of g_s and g_r on standardised features (Table I varies sigma).
    nu, nu_r : float in (0, 1]
        One-class SVM nu of g_s (0.1) and g_r (1e-3).
    eps : float >= 0 or None
        Allowable surrogate loss of Eq. 4 (None: 0 / median L2 error, see above).
    engine : KernelEngine or None
        Shared distance cache of the run; None creates a private one.
    """

    def __init__(
        self,
        sigma: float,
        sigma_r: float,
        nu: float = 0.1,
        nu_r: float = 1e-3,
        eps: float | None = None,
        engine: KernelEngine | None = None,
    ) -> None:
        self.sigma = sigma
        self.sigma_r = sigma_r
        self.nu = nu
        self.nu_r = nu_r
        self.eps = eps
        self.engine = engine

    def fit(self, X: np.ndarray, U: np.ndarray, policy: BaseEstimator) -> SHIV:
        """Split D by Eq. 4 and fit g_s and g_r (Eq. 5) on the engine's distances."""
        sigma = check_positive("sigma", self.sigma)
        sigma_r = check_positive("sigma_r", self.sigma_r)
        nu = check_fraction("nu", self.nu)
        nu_r = check_fraction("nu_r", self.nu_r)
        if self.eps is not None and (
            isinstance(self.eps, bool)
            or not isinstance(self.eps, numbers.Real)
            or not np.isfinite(self.eps)
            or self.eps < 0
        ):
            raise ValueError(f"eps must be None or a finite number >= 0, got {self.eps!r}")
        X, U = check_training_data(X, U, policy)
        loss = surrogate_loss(policy, X, U)
        if self.eps is not None:
            self.eps_ = float(self.eps)
        elif is_classifier(policy):
            self.eps_ = 0.0
        else:
            self.eps_ = float(np.median(loss))
        self.labels_ = np.where(loss <= self.eps_, 1, -1).astype(np.int8)
        engine = self._fit_engine(X)
        safe_rows = np.flatnonzero(self.labels_ == 1)
        risky_rows = np.flatnonzero(self.labels_ == -1)
        self.g_s_: LevelSet | None = (
            fit_level_set(engine, safe_rows, sigma, nu) if safe_rows.size else None
        )
        self.g_r_: LevelSet | None = (
            fit_level_set(engine, risky_rows, sigma_r, nu_r) if risky_rows.size else None
        )
        return self

    def level_sets(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g_s(x) and g_r(x) in {1, 0, -1} (int8 arrays); an empty set gives all -1."""
        self._check_fitted("labels_")
        sqdist = self._query_sqdist(X)
        outside = np.full(sqdist.shape[0], -1, dtype=np.int8)
        g_s = outside if self.g_s_ is None else self.g_s_.membership(sqdist)
        g_r = outside.copy() if self.g_r_ is None else self.g_r_.membership(sqdist)
        return g_s, g_r

    def is_risky(self, X: np.ndarray) -> np.ndarray:
        """Eq. 5: risky unless g_s(x) = 1 and g_r(x) = -1."""
        g_s, g_r = self.level_sets(X)
        return ~((g_s == 1) & (g_r == -1))
