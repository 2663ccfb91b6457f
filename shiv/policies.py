"""Policies are scikit-learn estimators; this module fits them and measures their loss."""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import clone, is_classifier


def fit_policy(estimator: Any, X: np.ndarray, U: np.ndarray) -> Any:
    """Step 1 of the learner (paper Eq. 6): a fresh clone of ``estimator`` fitted on D_k."""
    return clone(estimator).fit(X, U)


def surrogate_loss(policy: Any, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Per-state surrogate loss l(pi(x), u) (paper Sec. III).

    0-1 loss for classifiers (discrete controls), squared L2 distance for regressors.
    """
    predicted = policy.predict(X)
    if is_classifier(policy):
        return (predicted != U).astype(float)
    diff = np.asarray(predicted, dtype=float).reshape(len(X), -1) - np.asarray(
        U, dtype=float
    ).reshape(len(X), -1)
    return np.sum(diff**2, axis=1)
