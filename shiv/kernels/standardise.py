"""Per-dimension standardisation applied before every kernel (SPEC "Query selectors").

The authors standardise features (zero mean, unit variance per dimension) before the RBF
kernel; that is what makes sigma = 200 a sensible bandwidth on ~10^4-dimensional HOG
vectors. Dimensions that do not vary in the reference data (e.g. HOG cells that are always
empty) get scale 1 so they neither divide by zero nor blow up noise.
"""

from __future__ import annotations

import numpy as np

_RELATIVE_CONSTANT_TOL = 10.0 * np.finfo(np.float64).eps


def fit_standardisation(
    X: np.ndarray, min_scale: float = 0.0, feature_weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and scale per column of ``X`` (n, d); constant columns get scale 1.

    A column counts as constant when its standard deviation is below 10 machine epsilons
    relative to its magnitude (the rule scikit-learn's ``StandardScaler`` uses), so that a
    column that is constant up to rounding is not inflated to unit variance. ``min_scale``
    floors every scale: a dimension that barely varies in D0 (an object that was never
    pushed in a single demonstration) then does not turn every later episode into an
    outlier.

    ``feature_weights`` (d,) says how many features of the represented state each column
    stands for, when repeated features are stored once times sqrt(count) (the driving
    domain's compact HOG). The statistics are then those of the represented features
    (column / sqrt(count)) and the returned mean is scaled back, so that ``standardise``
    gives each column sqrt(count) times the standardised represented feature: squared
    distances equal those of the full standardised vector.
    """
    X = np.asarray(X, dtype=np.float64)
    root = None
    if feature_weights is not None:
        root = np.sqrt(np.asarray(feature_weights, dtype=np.float64))
        if root.shape != (X.shape[1],) or not np.all(root > 0):
            raise ValueError(
                f"feature_weights must be {X.shape[1]} positive counts, one per column; got "
                f"shape {root.shape}"
            )
        X = X / root
    mean = X.mean(axis=0)
    std = X.std(axis=0)
    constant = std <= _RELATIVE_CONSTANT_TOL * np.maximum(np.abs(mean), 1.0)
    scale = np.maximum(np.where(constant, 1.0, std), float(min_scale))
    if root is not None:
        mean = mean * root
    return mean, scale


def standardise(X: np.ndarray, mean: np.ndarray, scale: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """``(X - mean) / scale`` computed in float64, returned C-contiguous in ``dtype``.

    Working in float64 and casting once makes the result a deterministic function of the
    values of ``X`` (whatever its input dtype), which the engine relies on to recognise rows
    it has seen before.
    """
    Z = (np.asarray(X, dtype=np.float64) - mean) / scale
    return np.ascontiguousarray(Z, dtype=dtype)
