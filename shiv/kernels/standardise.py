"""Per-dimension standardisation applied before every RBF kernel of Eq. 3 (paper Sec. IV).

The authors standardise features (zero mean, unit variance per dimension) before the RBF
kernel; that is what makes sigma = 200 a sensible bandwidth on ~10^4-dimensional HOG
vectors. Dimensions that do not vary in the reference data (e.g. HOG cells that are always
empty) get scale 1 so they neither divide by zero nor blow up noise.
"""

from __future__ import annotations

import numpy as np

from shiv.params import InvalidParameterError

_RELATIVE_CONSTANT_TOL = 10.0 * np.finfo(np.float64).eps


def check_min_scale(min_scale: float | np.ndarray, n_columns: int | None = None) -> np.ndarray:
    """The scale floor as a float64 array: a finite number >= 0, or one per column.

    With ``n_columns`` None (no data yet) an array of any length passes; with it, only a
    number or ``n_columns`` of them. :class:`shiv.params.InvalidParameterError` if not.
    """
    per_column = "one per column" if n_columns is None else f"{n_columns} of them, one per column"
    try:
        floor = np.asarray(min_scale, dtype=np.float64)
    except (TypeError, ValueError):
        floor = np.array(np.nan)
    shapes = ((), (n_columns,)) if n_columns is not None else ((), floor.shape[:1])
    if floor.shape not in shapes or not np.all(np.isfinite(floor) & (floor >= 0)):
        raise InvalidParameterError("min_scale", min_scale, f"a finite number >= 0 or {per_column}")
    return floor


def fit_standardisation(
    X: np.ndarray,
    min_scale: float | np.ndarray = 0.0,
    feature_weights: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and scale per column of ``X`` (n, d); constant columns get scale 1.

    A column counts as constant when its standard deviation is below 10 machine epsilons
    relative to its magnitude (the rule scikit-learn's ``StandardScaler`` uses), so that a
    column that is constant up to rounding is not inflated to unit variance. Without a floor
    this is ``StandardScaler().fit(X)``'s ``mean_`` and ``scale_``.

    ``min_scale`` (>= 0, a number or one per column, in feature units) floors every scale,
    constant columns' included: scale = max(std or 1, min_scale). The floor is the smallest
    spread a feature is credited with, so a dimension that barely varies in D (the target's
    pose in a single grasping demonstration: D0 std 0.001-0.12 position units on
    development trials 5000-5003, while every episode draws the target anew with std 0.75
    units) does not make every later state an outlier. Each domain sets it in its units
    from a fact about its features (``conf/domain/*.yaml``, ``kernel.min_scale``).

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
    floor = check_min_scale(min_scale, X.shape[1])
    mean = X.mean(axis=0)
    std = X.std(axis=0)
    constant = std <= _RELATIVE_CONSTANT_TOL * np.maximum(np.abs(mean), 1.0)
    scale = np.maximum(np.where(constant, 1.0, std), floor)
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


def fit_standardisation_chunked(
    X: np.ndarray,
    min_scale: float | np.ndarray = 0.0,
    feature_weights: np.ndarray | None = None,
    chunk: int = 4096,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`fit_standardisation` in two passes over row blocks of ``X``.

    The same rule (constant columns, ``min_scale`` floor, ``feature_weights``) without a
    float64 copy of ``X``: the approximate kernel path uses it so that its memory stays
    O(n m) plus ``X`` itself (which may be a memory map). Mean and scale equal
    :func:`fit_standardisation`'s up to rounding (numpy sums pairwise, this sums block by
    block), so the exact path keeps the one-pass function.
    """
    n, d = X.shape
    root = None
    if feature_weights is not None:
        root = np.sqrt(np.asarray(feature_weights, dtype=np.float64))
        if root.shape != (d,) or not np.all(root > 0):
            raise ValueError(
                f"feature_weights must be {d} positive counts, one per column; got "
                f"shape {root.shape}"
            )
    floor = check_min_scale(min_scale, d)

    def blocks():
        for start in range(0, n, chunk):
            B = np.array(X[start : start + chunk], dtype=np.float64)  # a copy: never X
            yield B if root is None else B / root

    total = np.zeros(d)
    for B in blocks():
        total += B.sum(axis=0)
    mean = total / n
    ss = np.zeros(d)
    for B in blocks():
        B -= mean
        ss += np.einsum("ij,ij->j", B, B)
    std = np.sqrt(ss / n)
    constant = std <= _RELATIVE_CONSTANT_TOL * np.maximum(np.abs(mean), 1.0)
    scale = np.maximum(np.where(constant, 1.0, std), floor)
    if root is not None:
        mean = mean * root
    return mean, scale
