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

import numpy as np

from shiv.kernels.approx import ApproxLevelSet, ApproxQuery, NystroemStore, SubsetLevelSet
from shiv.kernels.exact import ExactStore
from shiv.kernels.ocsvm import LevelSet
from shiv.kernels.primitives import rbf_from_sqdist
from shiv.kernels.standardise import check_min_scale, standardise
from shiv.kernels.store import KernelStore, new_stats
from shiv.params import InvalidParameterError, check_choice, check_int

__all__ = [
    "APPROX_MODES",
    "DEFAULT_APPROX_THRESHOLD",
    "DEFAULT_N_COMPONENTS",
    "KernelEngine",
    "KernelEngineReset",
    "fit_level_set",
    "rbf_from_sqdist",
]

log = logging.getLogger(__name__)

_ALLOWED_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))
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
        exactly (:func:`fit_level_set`; None:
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
      every row of ``X`` is standardised anew and the whole distance matrix recomputed (its
      cost: ``benchmarks/bench_refit.py``); the engine then holds exactly ``X`` (a prefix fit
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
        self.dtype = dtype
        self.query_cache_rows = query_cache_rows
        self.min_scale = min_scale
        self.feature_weights = feature_weights
        self.standardise = standardise
        self.approx = approx
        self.n_components = n_components
        self.approx_seed = approx_seed
        self.approx_threshold = approx_threshold
        self.exact_max_rows = exact_max_rows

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
    def _held(self) -> KernelStore | None:
        """The store holding D (None before the first fit)."""
        return getattr(self, "_kstore", None)

    @property
    def approximate_(self) -> bool:
        """Whether the engine holds D on the Nystroem path (no n x n matrix)."""
        store = self._held
        return store is not None and store.approximate

    @property
    def store_(self) -> NystroemStore:
        """The Nystroem path's landmarks, distances to them and feature maps."""
        if not self.approximate_:
            raise RuntimeError("KernelEngine holds D exactly; there is no Nystroem store")
        return self._held

    @property
    def n_rows(self) -> int:
        """Number of rows of D held."""
        store = self._held
        return 0 if store is None else store.n_rows

    @property
    def n_features(self) -> int | None:
        """Feature dimension of the held rows (None before the first fit)."""
        store = self._held
        return None if store is None else store.n_features

    @property
    def mean_(self) -> np.ndarray:
        """Per-dimension centre of the held rows (distances do not depend on it)."""
        return self._require_fitted().mean

    @property
    def scale_(self) -> np.ndarray:
        """Per-dimension scale of the held rows (``refit``: of the last fit that changed it)."""
        return self._require_fitted().scale

    @property
    def sqdist_(self) -> np.ndarray:
        """Read-only view of the squared distances between all held rows (n x n)."""
        view = self._exact("sqdist_").sqdist.view()
        view.flags.writeable = False
        return view

    @property
    def capacity(self) -> int:
        """Rows the exact path's buffers can hold before they are reallocated (else 0)."""
        store = self._held
        return store.capacity if isinstance(store, ExactStore) else 0

    @property
    def nbytes(self) -> int:
        """Bytes held by the cache (rows, norms, distances, query cache)."""
        store = self._held
        return 0 if store is None else store.nbytes

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Standardise ``X`` with the engine's current mean and scale, in the engine dtype."""
        store = self._require_fitted()
        X = self._check_rows(X, "X")
        return standardise(X, store.mean, store.scale, np.dtype(self.dtype))

    def fit(self, X: np.ndarray) -> KernelEngine:
        """Make the engine hold ``X`` (n, d) as its leading rows; see the class docstring."""
        self.check_params()
        X = self._as_2d(X, "X")
        if self._held is None:
            self.generation_ = 0
            self.stats_ = new_stats()
        store = self._held
        approximate = self._use_approx(X)
        if store is None or store.approximate != approximate:
            if store is not None and not self._continues(store, X):
                self._warn_reset(store, X)
            if approximate and self.approx == "auto":
                log.info(
                    "KernelEngine: D has %d rows > approx_threshold=%d: switching from the "
                    "exact kernel path to the Nystroem approximation (%d components, seed %d)",
                    X.shape[0],
                    self.approx_threshold,
                    self.n_components,
                    self.approx_seed,
                )
            self._start_over(X, approximate)
        elif not self._continues(store, X):
            self._warn_reset(store, X)
            self._start_over(X, approximate)
        else:
            self._grow(store, X)
        self._held.note_fit(X)
        return self

    def _grow(self, store: KernelStore, X: np.ndarray) -> None:
        """``X`` continues the held rows: restandardise (refit, scale changed) or append."""
        n = X.shape[0]
        if self.standardise == "refit" and n != store.n_rows:
            mean, scale = store.standardisation(X)
            if not np.array_equal(scale, store.scale):
                self._restart(store, X, mean, scale)
                return
        if n > store.n_rows:
            if store.needs_restart(n):
                self._restart(store, X, store.mean, store.scale)
            else:
                store.append(X)

    def _start_over(self, X: np.ndarray, approximate: bool) -> None:
        """A new store of the chosen kind holding exactly ``X``, standardised on ``X``."""
        dtype = np.dtype(self.dtype)
        common = dict(
            min_scale=self.min_scale, feature_weights=self.feature_weights, stats=self.stats_
        )
        if approximate:
            store: KernelStore = NystroemStore(
                self.n_components,
                self.approx_seed,
                dtype,
                exact_max_rows=self.exact_max_rows,
                **common,
            )
        else:
            store = ExactStore(dtype, query_cache_rows=self.query_cache_rows, **common)
        self._restart(store, X, *store.standardisation(X))
        self._kstore = store

    def _restart(
        self, store: KernelStore, X: np.ndarray, mean: np.ndarray, scale: np.ndarray
    ) -> None:
        """Every distance recomputed: selectors fitted before must refit (``generation_``)."""
        store.restart(X, mean, scale)
        self.generation_ += 1

    def query_sqdist(self, X: np.ndarray) -> np.ndarray:
        """Squared distances (m, n_rows) of the standardised rows of ``X`` to every held row.

        Results are cached per batch (see ``query_cache_rows``): scoring the same batch again
        costs only hashing it, and after D grew only the new columns are computed.
        """
        store = self._exact("query_sqdist")
        return store.query(self._check_rows(X, "X"), self.generation_)

    def query(self, X: np.ndarray) -> np.ndarray | ApproxQuery:
        """What a selector scores ``X`` with: :meth:`query_sqdist` on the exact path, an
        :class:`~shiv.kernels.approx.ApproxQuery` (distances to the landmarks, features
        per sigma) on the Nystroem path. The last Nystroem batch is kept, so several
        selectors scoring one roll-out share it."""
        store = self._require_fitted()
        return store.query(self._check_rows(X, "X"), self.generation_)

    def level_set(
        self, rows: np.ndarray, sigma: float, nu: float
    ) -> LevelSet | ApproxLevelSet | SubsetLevelSet:
        """A one-class SVM on held rows ``rows``; see :func:`fit_level_set`."""
        return self._require_fitted().level_set(rows, sigma, nu)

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
        return self.store_.standardised_rows(rows)

    def _use_approx(self, X: np.ndarray) -> bool:
        if self.approx == "nystroem":
            return True
        if self.approx == "none":
            return False
        if X.shape[0] > self.approx_threshold:
            return True
        # a prefix of approximately held data stays on the Nystroem path
        store = self._held
        return store is not None and store.approximate and self._continues(store, X)

    @staticmethod
    def _continues(store: KernelStore, X: np.ndarray) -> bool:
        """Whether ``X`` and the held rows agree on their common leading rows."""
        return X.shape[1] == store.n_features and store.holds_prefix(X)

    def _warn_reset(self, store: KernelStore, X: np.ndarray) -> None:
        warnings.warn(
            f"KernelEngine was fitted on {X.shape[0]} rows that do not extend the "
            f"{store.n_rows} rows it holds; recomputing from scratch with new "
            "standardisation (selectors fitted before must be refitted)",
            KernelEngineReset,
            stacklevel=3,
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

    def _require_fitted(self) -> KernelStore:
        store = self._held
        if store is None:
            raise RuntimeError("KernelEngine holds no data yet; call fit(X) first")
        return store

    def _exact(self, what: str) -> ExactStore:
        store = self._require_fitted()
        if store.approximate:
            raise RuntimeError(
                f"KernelEngine.{what} exists on the exact path only; this engine holds "
                f"{self.n_rows} rows on the Nystroem path (approx={self.approx!r}); use query()"
            )
        return store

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


def fit_level_set(
    engine: KernelEngine, rows: np.ndarray, sigma: float, nu: float
) -> LevelSet | ApproxLevelSet | SubsetLevelSet:
    """Fit ``OneClassSVM(kernel='precomputed', nu=nu, tol=solver_tol(nu, len(rows)))``
    (paper Sec. IV, Eq. 3) on held rows ``rows`` of ``engine``.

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
    return engine.level_set(rows, sigma, nu)
