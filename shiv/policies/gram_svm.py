"""Linear SVM policy solved in the dual on a shared, incrementally grown Gram matrix.

The driving domain's policy is a linear SVM with slack penalty C = 0.01 (paper Sec. VI-A.1).
On the full 27,225-value HOG descriptor ``LinearSVC`` (liblinear, primal/dual coordinate
descent over the features) is slow at the sizes DAgger reaches (n = 1,200 ... 5,400); on the
compact HOG the environment now observes (2,025 values, the same inner products) it is fast
(``benchmarks/bench_policy.py``, BENCHMARKS.md), so driving uses ``LinearSVC`` again and this
estimator is the option ``policy=gram_linear_svm`` for data with many more features than
rows. With n << d the dual is much cheaper: its only data is the n x n linear Gram matrix
G = X X^T, which libsvm (``SVC(kernel="precomputed")``) solves quickly, and G can be grown
incrementally, because DAgger's data set only grows (D_{k+1} = D_k plus new rows) and the
query-by-committee members are fitted on subsets of the same rows.

:class:`GramCache` holds the rows seen so far and G among them; :class:`GramLinearSVC` is
the scikit-learn classifier. GramCache's docstring states the memory bound.
"""

from __future__ import annotations

import hashlib
import numbers
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.svm import SVC
from sklearn.utils import check_scalar
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

_DTYPES = {"float64": np.float64, "float32": np.float32}
#: The most rows a GramCache holds: G is n x n float64 (7.2 GB at 30,000 rows, and as much
#: again while it grows), so past this the dual is refused rather than left to exhaust memory
#: (a long driving run's D of 10^5 states would need 80 GB); LinearSVC's memory is linear in n.
MAX_ROWS = 30_000


def _row_digests(X: np.ndarray) -> list[bytes]:
    """SHA-1 of each row's bytes (the fastest hashlib digest here: SHA-NI, ~1.7 GB/s)."""
    return [hashlib.sha1(row.data, usedforsecurity=False).digest() for row in X]


class GramCache:
    """The rows seen so far and their linear Gram matrix, shared across the fits of a run.

    ``gram(X)`` returns ``X @ X.T`` for any X whose rows are held (in any order, any subset)
    by gathering from the stored G; rows not held yet are added first, computing only their
    products with the held rows and among themselves (one BLAS product per held block plus
    one for the new block). Rows are identified by the SHA-1 digest of their float64 bytes:
    a full-row digest, so two rows share an index only if they are bit-identical (up to a
    2**-160 collision chance); rows that differ only in representation (e.g. -0.0 and 0.0)
    are simply held twice.

    Parameters
    ----------
    dtype:
        ``"float32"`` (default) or ``"float64"``: the precision in which rows are held and
        products computed; G itself is always float64 (libsvm needs it). Driving HOG
        observations are float32 values, so float32 holds them exactly; it halves the
        memory and speeds up the products, at a relative error of 5e-7 in G (measured on
        a driving DAgger sequence: the same held-out accuracy at every size, see
        BENCHMARKS.md). float64 is exact for any input.

    Memory: the rows (n * d * itemsize) plus G (n * n * 8 bytes), plus a transient copy of
    G while it grows. For a paper-scale driving run (n = 5,500, d = 27,225): rows 0.60 GB
    (float32, the default) or 1.20 GB (float64), G 0.24 GB; transiently ~0.5 GB more while
    G grows and while a fit gathers its sub-matrix. Measured after a 5,394-row driving
    sequence: 0.82 GB (float32), 1.41 GB (float64).

    Size: at most :data:`MAX_ROWS` rows; adding more raises ``ValueError`` (use
    ``policy=linear_svm`` for such data sets, e.g. ``scale=long``).

    Cost of a lookup: one SHA-1 of each row of X plus gathering the (n, n) sub-matrix.

    Sharing: ``copy.deepcopy`` (and therefore ``sklearn.base.clone`` of an estimator that
    holds the cache as a parameter) returns the same object on purpose, so that a policy's
    clones (the learner's refits, the committee members) all reuse one cache.
    """

    def __init__(self, dtype: str = "float32") -> None:
        if dtype not in _DTYPES:
            raise ValueError(f"dtype must be one of {sorted(_DTYPES)}, got {dtype!r}")
        self.dtype = dtype
        self.clear()

    def __deepcopy__(self, memo: dict) -> GramCache:
        """Return self: the cache is shared on purpose by every clone of a policy."""
        return self

    def __len__(self) -> int:
        """Number of distinct rows held."""
        return self._gram.shape[0]

    @property
    def nbytes(self) -> int:
        """Bytes held (rows and G)."""
        return sum(block.nbytes for block in self._blocks) + self._gram.nbytes

    def clear(self) -> None:
        """Forget every row (frees the memory; e.g. before the next trial of a sweep)."""
        self._index: dict[bytes, int] = {}
        self._blocks: list[np.ndarray] = []
        self._gram = np.zeros((0, 0))
        self._n_features: int | None = None

    def indices(self, X: np.ndarray) -> np.ndarray:
        """Indices (n,) of X's rows in the cache, adding the rows not held yet."""
        X = self._check(X)
        digests = _row_digests(X)
        n_held = len(self)
        fresh: dict[bytes, int] = {}
        new_positions: list[int] = []
        idx = np.empty(X.shape[0], dtype=np.intp)
        for i, key in enumerate(digests):
            j = self._index.get(key)
            if j is None:
                j = fresh.get(key)
                if j is None:
                    j = fresh[key] = n_held + len(new_positions)
                    new_positions.append(i)
            idx[i] = j
        if new_positions:
            fresh_rows = X if len(new_positions) == X.shape[0] else X[np.asarray(new_positions)]
            self._append(fresh_rows)
            self._index.update(fresh)
        return idx

    def gram(self, X: np.ndarray) -> np.ndarray:
        """``X @ X.T`` (n, n) float64, C-contiguous, from the held products."""
        idx = self.indices(X)
        n = idx.size
        if n and np.array_equal(idx, np.arange(idx[0], idx[0] + n)):
            start = int(idx[0])
            return np.ascontiguousarray(self._gram[start : start + n, start : start + n])
        return self._gram[np.ix_(idx, idx)]

    def _check(self, X: np.ndarray) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2:
            raise ValueError(f"X must be a 2-D array (n_samples, n_features), got shape {X.shape}")
        if self._n_features is not None and X.shape[1] != self._n_features:
            raise ValueError(
                f"X has {X.shape[1]} features but this GramCache holds rows of "
                f"{self._n_features}; use one cache per data set"
            )
        return X

    def _append(self, rows: np.ndarray) -> None:
        """Hold ``rows`` (m, d) (all unseen) and extend G by their products."""
        n, m = len(self), rows.shape[0]
        if n + m > MAX_ROWS:
            raise ValueError(
                f"GramLinearSVC would hold {n + m:,} rows: its n x n float64 Gram matrix "
                f"needs {8 * (n + m) ** 2 / 2**30:.1f} GB (twice that while it grows), and it "
                f"refuses more than {MAX_ROWS:,} rows; use policy=linear_svm (LinearSVC, "
                "memory linear in n) for a data set this large"
            )
        new = np.ascontiguousarray(rows, dtype=_DTYPES[self.dtype])
        gram = np.empty((n + m, n + m))
        gram[:n, :n] = self._gram
        offset = 0
        for block in self._blocks:
            cross = new @ block.T
            gram[n:, offset : offset + block.shape[0]] = cross
            gram[offset : offset + block.shape[0], n:] = cross.T
            offset += block.shape[0]
        inner = new @ new.T
        gram[n:, n:] = (inner + inner.T) / 2
        self._gram = gram
        self._blocks.append(new)
        self._n_features = new.shape[1]


class GramLinearSVC(ClassifierMixin, BaseEstimator):
    """Linear SVM (hinge loss, L2-regularised w, unregularised intercept) solved in its dual.

    Minimises ``0.5 |w|^2 + C sum_i max(0, 1 - y_i (w.x_i + b))`` per binary problem with
    libsvm on the precomputed linear Gram matrix (``SVC(kernel="precomputed", C=C)``), then
    recovers the primal ``coef_ = dual_coef_ @ X[support_]`` (as one product of the
    (K, n) zero-padded dual coefficients with X) and ``intercept_``, so
    prediction is one dot product per class (``X @ coef_.T + intercept_``), as cheap as
    ``LinearSVC``'s. Multi-class is one-vs-rest like ``LinearSVC``: for K > 2 classes, K
    binary SVMs of ``y == c`` against the rest (fitted in two threads; libsvm releases the
    GIL), prediction by the largest decision value; for 2 classes one SVM whose positive
    class is ``classes_[1]``. If y holds a single class the fit is trivial: ``coef_`` is
    zero, ``decision_function`` is constantly 0 and ``predict`` returns that class.

    This is the classic L1-loss SVM, not ``LinearSVC``'s default (squared hinge, penalised
    intercept); both are linear SVMs with slack penalty C (paper Sec. VI-A.1) and reach the
    same held-out accuracy on driving data (see BENCHMARKS.md).

    Parameters
    ----------
    C:
        Slack penalty (> 0); the paper uses 0.01.
    gram_cache:
        A :class:`GramCache` shared by the fits of a run (``clone`` keeps sharing it), or
        None: each fit computes ``X @ X.T`` in a private cache that it then drops.
    """

    def __init__(self, C: float = 0.01, gram_cache: GramCache | None = None) -> None:
        self.C = C
        self.gram_cache = gram_cache

    def fit(self, X: np.ndarray, y: np.ndarray) -> GramLinearSVC:
        """Fit the one-vs-rest SVMs on (X, y); returns self.

        y must hold class labels: a continuous target raises ValueError (as every
        scikit-learn classifier does) instead of being split into one class per value.
        """
        check_scalar(self.C, "C", numbers.Real, min_val=0, include_boundaries="neither")
        if self.gram_cache is not None and not isinstance(self.gram_cache, GramCache):
            raise TypeError(
                f"gram_cache must be a GramCache or None, got {type(self.gram_cache).__name__}"
            )
        X, y = validate_data(self, X, y, dtype=np.float64, order="C")
        check_classification_targets(y)
        self.classes_, y_index = np.unique(y, return_inverse=True)
        n_classes = self.classes_.size
        d = X.shape[1]
        if n_classes == 1:
            self.coef_ = np.zeros((1, d))
            self.intercept_ = np.zeros(1)
            return self
        cache = self.gram_cache if self.gram_cache is not None else GramCache()
        gram = cache.gram(X)
        positives = [1] if n_classes == 2 else range(n_classes)
        workers = 1 if n_classes == 2 else 2
        with ThreadPoolExecutor(max_workers=workers) as pool:
            fits = list(pool.map(lambda c: self._fit_binary(gram, y_index == c), positives))
        duals = np.zeros((len(fits), X.shape[0]))
        for row, (dual, support, _) in zip(duals, fits, strict=True):
            row[support] = dual[0]
        self.coef_ = duals @ X
        self.intercept_ = np.array([intercept for _, _, intercept in fits])
        return self

    def _fit_binary(
        self, gram: np.ndarray, positive: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Dual coefficients (1, n_sv), support indices and intercept for one binary SVM."""
        svc = SVC(kernel="precomputed", C=float(self.C)).fit(gram, positive)
        return svc.dual_coef_, svc.support_, float(svc.intercept_[0])

    def decision_function(self, X: np.ndarray) -> np.ndarray:
        """``X @ coef_.T + intercept_``: (n,) for one or two classes, else (n, K)."""
        check_is_fitted(self, "coef_")
        X = validate_data(self, X, reset=False)
        scores = X @ self.coef_.T + self.intercept_
        return scores[:, 0] if scores.shape[1] == 1 else scores

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The class with the largest decision value (binary: ``classes_[1]`` if > 0)."""
        scores = self.decision_function(X)
        if self.classes_.size == 1:
            return np.repeat(self.classes_, scores.shape[0])
        if scores.ndim == 1:
            return self.classes_[(scores > 0).astype(np.intp)]
        return self.classes_[np.argmax(scores, axis=1)]
