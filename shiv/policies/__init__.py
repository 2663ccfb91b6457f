"""Policies are scikit-learn estimators built from config; this module fits them (Eq. 6)."""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import clone


def fit_policy(estimator: Any, X: np.ndarray, U: np.ndarray) -> Any:
    """Step 1 of the learner (paper Eq. 6): a fresh clone of ``estimator`` fitted on D_k."""
    return clone(estimator).fit(X, U)
