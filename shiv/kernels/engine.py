"""One cache of squared distances behind every kernel computation of a run.

Each online iteration of SHIV (paper Sec. V) appends the risky roll-out states to D and
refits the one-class SVMs of Eq. 4-5. At paper scale (HOG features: 27,225 values, stored
as 2,025 with ``feature_weights``, see :mod:`shiv.domains.driving.features`; D grows
from ~1,200 to ~5,500 states; ~700 states scored per iteration) the cost is dominated by
the inner products of the feature vectors, not by the SVM solver. The squared distances
between standardised rows do not depend on the bandwidth, so one matrix serves every
sigma, both SHIV sets (D_s and D_r are index subsets of D), the novelty OCSVM and MMD;
and because D only ever grows by rows the engine has already scored, each iteration costs
only the new rows.
"""

from __future__ import annotations

import logging
import warnings
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from shiv.kernels.approx import ApproxQuery, NystroemStore, _row_hashes
from shiv.kernels.standardise import (
    check_min_scale,
    fit_standardisation,
    fit_standardisation_chunked,
    standardise,
)
from shiv.params import InvalidParameterError, check_choice, check_int

log = logging.getLogger(__name__)

_ALLOWED_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))
_PREFIX_CHECK_CHUNK = 512
_MIN_HEADROOM = 4096
_GROWTH = 1.5
_STANDARDISE_MODES = ("refit", "frozen")
#: ``approx``: the exact n x n path, the Nystroem path, or exact up to ``approx_threshold``.
APPROX_MODES = ("none", "nystroem", "auto")
#: Landmarks of the Nystroem path (BENCHMARKS.md "Approximate kernels": agreement per m).
DEFAULT_N_COMPONENTS = 500
#: ``approx="auto"`` holds D exactly up to this many rows (BENCHMARKS.md: where the exact
#: path stops being both faster and within ~2 GB); the paper's largest D is 5,500.
DEFAULT_APPROX_THRESHOLD = 8000
_FINITE_CHECK_CHUNK = 8192


class KernelEngineReset(UserWarning):
    """The engine was fitted on data that does not extend what it holds and started over."""


@dataclass
class _QueryBatch:
    """Squared distances of one scored batch to the first ``sqdist.shape[1]`` held rows.

    Rows are recognised by Python's 64-bit hash of their standardised bytes, confirmed by
    their squared norm, so a false match needs a hash collision and equal norms.
    """

    row_keys: tuple[int, ...]
    sqnorms: np.ndarray
    sqdist: np.ndarray


def _row_keys(Z: np.ndarray) -> tuple[int, ...]:
    return tuple(hash(Z[i].tobytes()) for i in range(Z.shape[0]))


def _same_norms(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=1e-12, atol=0.0))


def _squared_norms(Z: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", Z, Z)


def _cross_sqdist(A: np.ndarray, sq_a: np.ndarray, B: np.ndarray, sq_b: np.ndarray) -> np.ndarray:
    """``||a_i - b_j||^2`` via one BLAS product, clipped at 0 against cancellation."""
    D = A @ B.T
    D *= -2.0
    D += sq_a[:, None]
    D += sq_b[None, :]
    np.maximum(D, 0.0, out=D)
    return D


def _self_sqdist(A: np.ndarray, sq_a: np.ndarray) -> np.ndarray:
    """Squared distances within ``A``: exactly symmetric with an exactly zero diagonal.

    ``A @ A.T`` runs as a symmetric rank-k update (half the flops of a general product,
    exactly symmetric output) and sq_i + sq_j is commutative, so D is symmetric bit for bit.
    """
    gram = A @ A.T
    gram *= 2.0
    D = np.add.outer(sq_a, sq_a)
    D -= gram
    del gram
    np.maximum(D, 0.0, out=D)
    np.fill_diagonal(D, 0.0)
    return D


def _self_sqdist_into(out: np.ndarray, A: np.ndarray, sq_a: np.ndarray) -> None:
    """:func:`_self_sqdist` written into ``out`` (n, n), e.g. a block of a larger buffer.

    Same values (-2 a_i.a_j + (sq_i + sq_j), exactly symmetric, zero diagonal) without the two
    n x n temporaries: at n = 5,500 that is 0.5 GB less touched per recompute.
    """
    np.matmul(A, A.T, out=out)
    out *= -2.0
    for start in range(0, out.shape[0], _PREFIX_CHECK_CHUNK):
        stop = min(start + _PREFIX_CHECK_CHUNK, out.shape[0])
        out[start:stop] += np.add.outer(sq_a[start:stop], sq_a)
    np.maximum(out, 0.0, out=out)
    np.fill_diagonal(out, 0.0)


def rbf_from_sqdist(sqdist: np.ndarray, sigma: float) -> np.ndarray:
    """The paper's kernel exp(-||x - x'||^2 / (2 sigma^2)) as a new float64 array."""
    K = np.array(sqdist, dtype=np.float64, copy=True)
    K *= -1.0 / (2.0 * sigma * sigma)
    np.exp(K, out=K)
    return K


class KernelEngine:
    """Incrementally grown squared-distance cache over the standardised rows of D.

    Parameters
    ----------
    standardise : "refit" (default) or "frozen"
        When the per-dimension standardisation (mean, scale) is estimated. ``refit``: from
        the data of every ``fit(X)``, i.e. on the current D, as the authors' code does (it
        refits ``StandardScaler`` each time it trains; see "Standardisation" below).
        ``frozen``: once, on the first data set (D0), kept while D grows (this project's
        earlier behaviour, kept as an ablation). See "Standardisation" below.
    dtype : "float64" (default) or "float32"
        Storage and arithmetic precision of the standardised rows and of all distances.
        float32 halves memory and roughly doubles BLAS speed; see the tests for how often
        its one-class SVM decisions differ from float64 (the SVM solver always runs in
        float64 on the kernel built from these distances).
    query_cache_rows : int, default 4096
        At most this many scored (queried) rows keep their distances to D, so that
        re-scoring the same batch (e.g. several selectors on one roll-out, Fig. 6) and
        appending scored states to D (the learner's aggregation step) reuse them.
        0 disables the cache.
    min_scale : float or array of shape (d,), default 0
        Floor of every dimension's standardisation scale, in feature units (per dimension
        if an array); see :func:`shiv.kernels.fit_standardisation` and the domain configs
        (``domain.kernel.min_scale``) for the per-domain values and their reasons.
    feature_weights : array of shape (d,) or None, default None
        How many represented features each column stands for (an environment's
        ``feature_weights``, e.g. the driving domain's compact HOG, which stores repeated
        blocks once times sqrt(count)); standardisation then gives the distances of the
        full standardised vector. None: one each.
    approx, n_components, approx_seed, approx_threshold : the Nystroem path
        ``"none"`` (exact), ``"nystroem"``, or ``"auto"`` (exact up to ``approx_threshold``
        rows); its number of landmarks and their seed (:mod:`shiv.kernels.approx`).
    exact_max_rows : int or None, default None
        On the Nystroem path, one-class SVMs on at most this many rows are still solved
        exactly (:func:`shiv.kernels.ocsvm.fit_level_set`; None:
        :data:`shiv.kernels.approx.EXACT_MAX_ROWS`, 5,000); 0 puts all on the features.

    Behaviour
    ---------
    ``fit(X)``: if the first rows of ``X`` are exactly the rows held (compared after
    standardisation with the held mean and scale), ``X`` continues the data the engine
    holds; anything else means a new data set: the engine starts over, warns with
    :class:`KernelEngineReset` (unless it was empty) and increments ``generation_`` so
    selectors fitted earlier refuse to score with a stale cache. When ``X`` continues the
    held data:

    * ``X`` equal to the held rows: nothing is computed (either mode).
    * ``frozen``: new rows are appended, computing only their distances (rows scored with
      :meth:`query_sqdist` before reuse their cached distances); a prefix of the held rows
      (selectors using the leading block) computes nothing.
    * ``refit``: the scale is estimated on ``X``. Squared distances between standardised rows
      depend on the scale only (the RBF kernel is translation invariant), so if it is
      bitwise the held one the frozen path above runs (the held centre is kept). Otherwise
      every row of ``X`` is standardised anew and the whole distance matrix recomputed (on
      the driving compact HOG, d = 2,025, n = 5,500: 0.7-2 s on this shared 2-core machine,
      ``benchmarks/bench_refit.py``); the engine then holds exactly ``X`` (a prefix fit
      drops the later rows), the query cache is emptied (its distances were computed under
      the old scale and are never served again) and ``generation_`` is incremented, so
      selectors fitted before the new scale refuse to score (the learner always refits its
      selector after the engine). This is the normal path on a grown D and does not warn.

    Standardisation
    ---------------
    The authors' code standardises with ``StandardScaler`` fitted on the current D every
    time it trains, and ``refit`` reproduces that: a one-class SVM here equals
    ``OneClassSVM(kernel="rbf")`` on ``StandardScaler().fit_transform(D)`` (with the floor
    below applied the same way), which the tests check over a growing D. Freezing the
    statistics of D0 differs most where it matters: when D0 is one demonstration (grasping),
    features the demonstration barely moved (the target's pose) get scales of a few
    thousandths and every later state lies tens of standardised units from D0 against
    sigma = 6, however much D has grown since. Zero-variance dimensions get scale 1, as in
    ``StandardScaler``; ``min_scale`` floors the rest (even with refit, iteration 0
    standardises on D0 alone).

    Memory (what is held; ``nbytes`` reports it): the standardised rows (n x d), their
    squared norms (n), the squared-distance matrix (n x n) and the query cache
    (<= ``query_cache_rows`` x n distances plus a hash and a norm per row), all in ``dtype``.
    Paper-scale driving, float64, n = 5,500: rows 89 MB on the compact HOG the environment
    observes (d = 2,025; 1.20 GB on the full 27,225-value descriptor), distances 242 MB,
    cache at most 180 MB (float32: half); a whole paper-scale driving run peaks at about
    0.7 GB resident (BENCHMARKS.md). The raw rows are not kept: a refit restandardises the
    ``X`` it is given. The buffers are allocated with headroom (first fit: max(2 n0,
    n0 + 4096) rows, then x1.5 when full) so that growing D copies rarely, and a refit
    rewrites them in place; the unused part is reserved address space that is never
    written, hence not resident. Transient peaks: a reallocation briefly holds old and new
    buffers; appending m rows holds an m x n block; fitting a one-class SVM on m rows builds
    an m x m float64 Gram matrix (the solver's input).
    """

    def __init__(
        self,
        dtype: str = "float64",
        query_cache_rows: int = 4096,
        min_scale: float | np.ndarray = 0.0,
        feature_weights: np.ndarray | None = None,
        standardise: str = "refit",
        approx: str = "auto",
        n_components: int = DEFAULT_N_COMPONENTS,
        approx_seed: int = 0,
        approx_threshold: int = DEFAULT_APPROX_THRESHOLD,
        exact_max_rows: int | None = None,
    ) -> None:
        self.standardise = standardise
        self.approx = approx
        self.n_components = n_components
        self.approx_seed = approx_seed
        self.approx_threshold = approx_threshold
        self.exact_max_rows = exact_max_rows
        self._store: NystroemStore | None = None
        self._last_query: tuple[tuple, ApproxQuery] | None = None
        self.dtype = dtype
        self.query_cache_rows = query_cache_rows
        self.min_scale = min_scale
        self.feature_weights = feature_weights
        self.generation_ = 0
        self._clear()

    def __deepcopy__(self, memo: dict) -> KernelEngine:
        """Return self: one engine is shared on purpose by every selector of a run, and
        ``sklearn.base.clone`` of a selector (which deep-copies its parameters) must keep
        that sharing, as the policies' shared ``GramCache`` does."""
        return self

    def __repr__(self) -> str:
        return (
            f"KernelEngine(standardise={self.standardise!r}, dtype={self.dtype!r}, "
            f"query_cache_rows={self.query_cache_rows}, min_scale={self.min_scale}, "
            f"approx={self.approx!r}) holding {self.n_rows} rows"
            + (" (Nystroem)" if self.approximate_ else "")
        )

    @property
    def approximate_(self) -> bool:
        """Whether the engine holds D on the Nystroem path (no n x n matrix)."""
        return self._store is not None

    @property
    def store_(self) -> NystroemStore:
        """The Nystroem path's landmarks, distances to them and feature maps."""
        if self._store is None:
            raise RuntimeError("KernelEngine holds D exactly; there is no Nystroem store")
        return self._store

    @property
    def n_rows(self) -> int:
        """Number of rows of D held."""
        if self._store is not None:
            return self._store.n
        return 0 if self._Z is None else self._Z.shape[0]

    @property
    def n_features(self) -> int | None:
        """Feature dimension of the held rows (None before the first fit)."""
        if self._store is not None:
            return self._store.landmarks.shape[1]
        return None if self._Z is None else self._Z.shape[1]

    @property
    def mean_(self) -> np.ndarray:
        """Per-dimension centre of the held rows (distances do not depend on it)."""
        self._require_fitted()
        return self._store.mean if self._store is not None else self._mean

    @property
    def scale_(self) -> np.ndarray:
        """Per-dimension scale of the held rows (``refit``: of the last fit that changed it)."""
        self._require_fitted()
        return self._store.scale if self._store is not None else self._scale

    @property
    def sqdist_(self) -> np.ndarray:
        """Read-only view of the squared distances between all held rows (n x n)."""
        self._require_fitted()
        self._require_exact("sqdist_")
        view = self._D2.view()
        view.flags.writeable = False
        return view

    @property
    def nbytes(self) -> int:
        """Bytes held by the cache (rows, norms, distances, query cache)."""
        if self._store is not None:
            return self._store.nbytes
        if self._Z is None:
            return 0
        cached = sum(
            batch.sqdist.nbytes + batch.sqnorms.nbytes + 8 * len(batch.row_keys)
            for batch in self._cache.values()
        )
        return self._Z.nbytes + self._sq.nbytes + self._D2.nbytes + cached

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Standardise ``X`` with the engine's current mean and scale, in the engine dtype."""
        self._require_fitted()
        X = self._check_rows(X, "X")
        return standardise(X, self.mean_, self.scale_, self._np_dtype)

    def fit(self, X: np.ndarray) -> KernelEngine:
        """Make the engine hold ``X`` (n, d) as its leading rows; see the class docstring."""
        self.check_params()
        self._np_dtype = np.dtype(self.dtype)
        X = self._as_2d(X, "X")
        if self._use_approx(X):
            self._fit_approx(X)
            return self
        if self._store is not None:
            self._warn_reset(X)
            self._store = None
            self._start_over(X, warn=False)
            return self
        if self._Z is None:
            self._start_over(X, warn=False)
            return self
        if X.shape[1] != self._Z.shape[1] or not self._holds_prefix(X):
            self._start_over(X, warn=True)
            return self
        if self.standardise == "refit" and X.shape[0] != self.n_rows:
            mean, scale = fit_standardisation(X, self.min_scale, self.feature_weights)
            if not np.array_equal(scale, self._scale):
                self._restandardise(X, mean, scale)
                return self
        if X.shape[0] > self.n_rows:
            self._append(X[self.n_rows :])
        return self

    def query_sqdist(self, X: np.ndarray) -> np.ndarray:
        """Squared distances (m, n_rows) of the standardised rows of ``X`` to every held row.

        Results are cached per batch (see ``query_cache_rows``): scoring the same batch again
        costs only hashing it, and after D grew only the new columns are computed.
        """
        self._require_fitted()
        self._require_exact("query_sqdist")
        Zq = self.transform(X)
        sq_q = _squared_norms(Zq)
        key = _row_keys(Zq)
        batch = self._cache.get(key)
        if batch is None or not _same_norms(batch.sqnorms, sq_q):
            sqdist = _cross_sqdist(Zq, sq_q, self._Z, self._sq)
            self.stats_["query_rows_computed"] += Zq.shape[0]
            self._remember(key, sq_q, sqdist)
        else:
            self._cache.move_to_end(key)
            self.stats_["query_rows_reused"] += Zq.shape[0]
            done = batch.sqdist.shape[1]
            if done < self.n_rows:
                extra = _cross_sqdist(Zq, sq_q, self._Z[done:], self._sq[done:])
                batch.sqdist = np.hstack([batch.sqdist, extra])
            sqdist = batch.sqdist
        view = sqdist[:, : self.n_rows]
        view.flags.writeable = False
        return view

    def query(self, X: np.ndarray) -> np.ndarray | ApproxQuery:
        """What a selector scores ``X`` with: :meth:`query_sqdist` on the exact path, an
        :class:`~shiv.kernels.approx.ApproxQuery` (distances to the landmarks, features
        per sigma) on the Nystroem path. The last Nystroem batch is kept, so several
        selectors scoring one roll-out share it."""
        self._require_fitted()
        if self._store is None:
            return self.query_sqdist(X)
        X = self._check_rows(X, "X")
        key = (self.generation_, self.n_rows, tuple(_row_hashes(X, 0, X.shape[0])))
        if self._last_query is not None and self._last_query[0] == key:
            self.stats_["query_rows_reused"] += X.shape[0]
            return self._last_query[1]
        batch = self._store.query(X, self.generation_)
        self.stats_["query_rows_computed"] += X.shape[0]
        self._last_query = (key, batch)
        return batch

    def features(self, sigma: float, rows: np.ndarray | None = None) -> np.ndarray:
        """Nystroem features (k, m) of held rows ``rows`` (all if None) for bandwidth sigma."""
        self._require_fitted()
        return self.store_.features(sigma, None if rows is None else np.asarray(rows))

    def standardised_rows(self, rows: np.ndarray) -> np.ndarray:
        """Nystroem path: the standardised rows ``rows`` of the ``X`` of the last fit.

        The engine keeps a reference to that ``X`` (no copy; the caller holds D anyway) so
        that small level sets can be solved exactly; valid until the next fit.
        """
        self._require_fitted()
        return self.store_.standardise(self._X_last[np.asarray(rows)])

    def _use_approx(self, X: np.ndarray) -> bool:
        if self.approx == "nystroem":
            return True
        if self.approx == "none":
            return False
        if X.shape[0] > self.approx_threshold:
            return True
        # a prefix of approximately held data stays on the Nystroem path
        return (
            self._store is not None
            and X.shape[1] == self.n_features
            and self._store.holds_prefix(X)
        )

    def _warn_reset(self, X: np.ndarray) -> None:
        warnings.warn(
            f"KernelEngine was fitted on {X.shape[0]} rows that do not extend the "
            f"{self.n_rows} rows it holds; recomputing from scratch with new "
            "standardisation (selectors fitted before must be refitted)",
            KernelEngineReset,
            stacklevel=4,
        )

    def _new_store(self, X: np.ndarray) -> None:
        self._store = NystroemStore(self.n_components, self.approx_seed, self._np_dtype)
        self._restart_store(X, *self._chunked_stats(X))

    def _chunked_stats(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return fit_standardisation_chunked(X, self.min_scale, self.feature_weights)

    def _restart_store(self, X: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> None:
        had_rows = self._store.n > 0
        self._store.restart(X, mean, scale)
        self.generation_ += 1
        self._last_query = None
        self.stats_["train_rows_computed"] += X.shape[0]
        if had_rows:
            self.stats_["rescales"] += 1

    def _fit_approx(self, X: np.ndarray) -> None:
        """The Nystroem path of :meth:`fit`: the same growth and standardisation rules."""
        self._X_last = X
        store = self._store
        if store is None:
            held_exact = self._Z is not None
            continues = held_exact and X.shape[1] == self._Z.shape[1] and self._holds_prefix(X)
            if held_exact and not continues:
                self._warn_reset(X)
            if self.approx == "auto":
                log.info(
                    "KernelEngine: D has %d rows > approx_threshold=%d: switching from the "
                    "exact kernel path to the Nystroem approximation (%d components, seed %d)",
                    X.shape[0],
                    self.approx_threshold,
                    self.n_components,
                    self.approx_seed,
                )
            stats = self.stats_
            self._clear()
            self.stats_ = stats
            self._new_store(X)
            return
        if X.shape[1] != self.n_features or not store.holds_prefix(X):
            self._warn_reset(X)
            self._new_store(X)
            return
        n = X.shape[0]
        if self.standardise == "refit" and n != store.n:
            mean, scale = self._chunked_stats(X)
            if not np.array_equal(scale, store.scale):
                self._restart_store(X, mean, scale)
                return
        if n > store.n:
            if store.needs_new_landmarks(n):
                self._restart_store(X, store.mean, store.scale)
            else:
                self.stats_["train_rows_computed"] += n - store.n
                store.append(X)
                self._last_query = None

    def _require_exact(self, what: str) -> None:
        if self._store is not None:
            raise RuntimeError(
                f"KernelEngine.{what} exists on the exact path only; this engine holds "
                f"{self.n_rows} rows on the Nystroem path (approx={self.approx!r}); use query()"
            )

    def check_params(self) -> None:
        """Raise :class:`shiv.params.InvalidParameterError` naming the first bad parameter.

        ``fit`` calls it first; it looks at the parameters only (the length of an array
        ``min_scale`` is checked against the data at fit), so whoever builds an engine from
        settings (the application, from ``domain.kernel``) can report a bad value before
        any data exist.
        """
        try:
            allowed = np.dtype(self.dtype) in _ALLOWED_DTYPES
        except TypeError:
            allowed = False
        if not allowed:
            raise InvalidParameterError("dtype", self.dtype, "'float64' or 'float32'")
        check_choice(self.standardise, "standardise", _STANDARDISE_MODES)
        check_int(self.query_cache_rows, "query_cache_rows", low=0)
        check_min_scale(self.min_scale)
        check_choice(self.approx, "approx", APPROX_MODES)
        check_int(self.n_components, "n_components", low=1)
        check_int(self.approx_threshold, "approx_threshold", low=0)
        check_int(self.approx_seed, "approx_seed", low=0)
        if self.exact_max_rows is not None:
            check_int(self.exact_max_rows, "exact_max_rows", low=0)

    @property
    def _Z(self) -> np.ndarray | None:
        return None if self._Zbuf is None else self._Zbuf[: self._n]

    @property
    def _sq(self) -> np.ndarray:
        return self._sqbuf[: self._n]

    @property
    def _D2(self) -> np.ndarray:
        return self._D2buf[: self._n, : self._n]

    def _clear(self) -> None:
        self._n = 0
        self._Zbuf: np.ndarray | None = None
        self._sqbuf = np.empty(0)
        self._D2buf = np.empty((0, 0))
        self._mean = np.empty(0)
        self._scale = np.empty(0)
        self._cache: OrderedDict[tuple[int, ...], _QueryBatch] = OrderedDict()
        self._row_index: dict[int, tuple[tuple[int, ...], int]] = {}
        self.stats_ = {
            "train_rows_computed": 0,
            "train_rows_reused": 0,
            "query_rows_computed": 0,
            "query_rows_reused": 0,
            "rescales": 0,
        }

    def _start_over(self, X: np.ndarray, warn: bool) -> None:
        if warn:
            warnings.warn(
                f"KernelEngine was fitted on {X.shape[0]} rows that do not extend the "
                f"{self.n_rows} rows it holds; recomputing from scratch with new "
                "standardisation (selectors fitted before must be refitted)",
                KernelEngineReset,
                stacklevel=3,
            )
        self._clear()
        mean, scale = fit_standardisation(X, self.min_scale, self.feature_weights)
        self._restandardise(X, mean, scale)

    def _restandardise(self, X: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> None:
        """Hold exactly ``X`` standardised with (mean, scale); every distance is recomputed.

        The buffers are reused when they are large enough. Cached query distances were
        computed under the previous scale: they are dropped, and ``generation_`` moves on so
        that selectors fitted before refuse to score.
        """
        had_rows = self._n > 0
        self.generation_ += 1
        self._cache.clear()
        self._row_index.clear()
        self._mean, self._scale = mean, scale
        n, d = X.shape
        self._n = 0
        if self._Zbuf is None or n > self.capacity or self._Zbuf.shape[1] != d:
            self._Zbuf = None
            self._sqbuf = np.empty(0)
            self._D2buf = np.empty((0, 0))
            self._reserve(max(2 * n, n + _MIN_HEADROOM), d)
        for start in range(0, n, _PREFIX_CHECK_CHUNK):
            stop = min(start + _PREFIX_CHECK_CHUNK, n)
            self._Zbuf[start:stop] = standardise(
                X[start:stop], self._mean, self._scale, self._np_dtype
            )
        self._n = n
        Z = self._Z
        self._sqbuf[:n] = _squared_norms(Z)
        _self_sqdist_into(self._D2buf[:n, :n], Z, self._sq)
        self.stats_["train_rows_computed"] += n
        if had_rows:
            self.stats_["rescales"] += 1

    def _reserve(self, capacity: int, d: int) -> None:
        """Make room for ``capacity`` rows, keeping the held ones.

        The buffers grow geometrically, so appending a few hundred rows per iteration does not
        copy all of D each time; pages beyond the held rows are never written, so the operating
        system does not back them with memory.
        """
        n = self._n
        Zbuf = np.empty((capacity, d), dtype=self._np_dtype)
        sqbuf = np.empty(capacity, dtype=self._np_dtype)
        D2buf = np.empty((capacity, capacity), dtype=self._np_dtype)
        if n:
            Zbuf[:n] = self._Z
            sqbuf[:n] = self._sq
            D2buf[:n, :n] = self._D2
        self._Zbuf, self._sqbuf, self._D2buf = Zbuf, sqbuf, D2buf

    @property
    def capacity(self) -> int:
        """Rows the buffers can hold before they are reallocated."""
        return 0 if self._Zbuf is None else self._Zbuf.shape[0]

    def _holds_prefix(self, X: np.ndarray) -> bool:
        n = min(X.shape[0], self.n_rows)
        for start in range(0, n, _PREFIX_CHECK_CHUNK):
            stop = min(start + _PREFIX_CHECK_CHUNK, n)
            Z = standardise(X[start:stop], self._mean, self._scale, self._np_dtype)
            if not np.array_equal(Z, self._Z[start:stop]):
                return False
        return True

    def _append(self, X_new: np.ndarray) -> None:
        n, m = self.n_rows, X_new.shape[0]
        Z_new = standardise(X_new, self._mean, self._scale, self._np_dtype)
        sq_new = _squared_norms(Z_new)
        cross = np.empty((m, n), dtype=self._np_dtype)
        missing = np.ones(m, dtype=bool)
        for i, row_key in enumerate(_row_keys(Z_new)):
            hit = self._row_index.get(row_key)
            if hit is None:
                continue
            batch, j = self._cache[hit[0]], hit[1]
            if batch.sqdist.shape[1] >= n and _same_norms(
                batch.sqnorms[j : j + 1], sq_new[i : i + 1]
            ):
                cross[i] = batch.sqdist[j, :n]
                missing[i] = False
        if missing.any():
            cross[missing] = _cross_sqdist(Z_new[missing], sq_new[missing], self._Z, self._sq)
        if n + m > self.capacity:
            self._reserve(max(n + m, int(_GROWTH * self.capacity)), Z_new.shape[1])
        self._Zbuf[n : n + m] = Z_new
        self._sqbuf[n : n + m] = sq_new
        self._D2buf[n : n + m, :n] = cross
        self._D2buf[:n, n : n + m] = cross.T
        self._D2buf[n : n + m, n : n + m] = _self_sqdist(Z_new, sq_new)
        self._n = n + m
        self.stats_["train_rows_computed"] += int(missing.sum())
        self.stats_["train_rows_reused"] += int(m - missing.sum())

    def _remember(self, key: tuple[int, ...], sq_q: np.ndarray, sqdist: np.ndarray) -> None:
        m = sq_q.shape[0]
        if m > self.query_cache_rows:
            return
        self._cache.pop(key, None)
        while self._cache and self._cached_rows() + m > self.query_cache_rows:
            old_key, old = self._cache.popitem(last=False)
            for row_key in old.row_keys:
                if self._row_index.get(row_key, (None,))[0] == old_key:
                    del self._row_index[row_key]
        self._cache[key] = _QueryBatch(row_keys=key, sqnorms=sq_q, sqdist=sqdist)
        for i, row_key in enumerate(key):
            self._row_index[row_key] = (key, i)

    def _cached_rows(self) -> int:
        return sum(len(batch.row_keys) for batch in self._cache.values())

    def _require_fitted(self) -> None:
        if self._Z is None and self._store is None:
            raise RuntimeError("KernelEngine holds no data yet; call fit(X) first")

    def _check_rows(self, X: np.ndarray, name: str) -> np.ndarray:
        X = self._as_2d(X, name)
        if X.shape[1] != self.n_features:
            raise ValueError(
                f"{name} has {X.shape[1]} features but the engine holds rows with "
                f"{self.n_features} features"
            )
        return X

    @staticmethod
    def _as_2d(X: np.ndarray, name: str) -> np.ndarray:
        X = np.asarray(X)
        if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
            raise ValueError(f"{name} must be a non-empty 2-D array (n, d), got shape {X.shape}")
        if not np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.complexfloating):
            raise ValueError(f"{name} must hold real numbers, got dtype {X.dtype}")
        for start in range(0, X.shape[0], _FINITE_CHECK_CHUNK):
            if not np.all(np.isfinite(X[start : start + _FINITE_CHECK_CHUNK])):
                raise ValueError(f"{name} contains NaN or infinite values")
        return X
