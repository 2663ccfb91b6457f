"""The approximate kernel path: Nystroem features instead of the n x n distance matrix.

At n = 10^5 labelled states the exact engine's n x n squared distances alone are 80 GB,
and an exact one-class SVM solve grows like n^2 to n^3. Above a threshold (or when asked,
``KernelEngine(approx="nystroem")``) the engine instead holds the squared distances of the
standardised rows of D to ``m`` landmark rows of D (n x m, O(n m) memory) and builds from
them, for each bandwidth, the explicit features of scikit-learn's
:class:`sklearn.kernel_approximation.Nystroem`: phi(x) = k(x, L) @ normalization_.T with
k(x, x') ~ phi(x) . phi(x'). The landmarks are the rows ``Nystroem(random_state=seed)``
would pick on the standardised D (the first m of ``RandomState(seed).permutation(n)``), so
a run is deterministic for a given seed.

Consumers (the selectors) see this module through :class:`ApproxQuery` (a scored batch's
distances to the landmarks, features per sigma) and :func:`fit_approx_level_set` (a
one-class SVM in the feature space):

the linear one-class SVM on the explicit features, solved by libsvm's one-class dual on
phi phi^T (``OneClassSVM(kernel="precomputed")``: the exact path's solver, nu, tolerance
and membership band, on the approximated kernel), on at most ``DUAL_MAX_ROWS`` rows at a
time (all rows, a working set, or a subsample; see :func:`fit_approx_level_set`). The
decision is in libsvm's units (sum(alpha) = nu n) on either path.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from sklearn.kernel_approximation import Nystroem
from sklearn.svm import OneClassSVM

#: Level sets with at most this many rows are solved in the dual on the Nystroem Gram
#: matrix (k x k float64: 200 MB at 5,000); larger ones with SGDOneClassSVM.
DUAL_MAX_ROWS = 5000
_CHUNK = 4096


def _rbf(sqdist: np.ndarray, sigma: float) -> np.ndarray:
    K = np.array(sqdist, dtype=np.float64, copy=True)
    K *= -1.0 / (2.0 * sigma * sigma)
    np.exp(K, out=K)
    return K


def three_valued(decision: np.ndarray, tol: float) -> np.ndarray:
    """Decision values as the paper's g(x): 1 above ``tol``, -1 below ``-tol``, else 0 (int8)."""
    out = np.zeros(decision.shape[0], dtype=np.int8)
    out[decision > tol] = 1
    out[decision < -tol] = -1
    return out


@dataclass
class NystroemMap:
    """One bandwidth's Nystroem map over the engine's landmarks.

    ``order`` permutes the landmark columns into sklearn's ``components_`` order;
    ``features(S)`` equals ``nystroem.transform(Z)`` for the rows Z whose squared distances
    to the landmarks are S (up to rounding of the distances).
    """

    sigma: float
    nystroem: Nystroem
    order: np.ndarray

    def features(self, sqdist_to_landmarks: np.ndarray) -> np.ndarray:
        """phi (k, m) float64 of rows given by their squared distances (k, m) to the landmarks."""
        out = np.empty((sqdist_to_landmarks.shape[0], self.order.size))
        T = self.nystroem.normalization_.T
        for start in range(0, out.shape[0], _CHUNK):
            stop = min(start + _CHUNK, out.shape[0])
            K = _rbf(sqdist_to_landmarks[start:stop][:, self.order], self.sigma)
            np.matmul(K, T, out=out[start:stop])
        return out


def fit_nystroem_map(landmarks: np.ndarray, sigma: float, seed: int) -> NystroemMap:
    """``Nystroem(kernel="rbf", gamma=1/(2 sigma^2))`` fitted on exactly the landmark rows."""
    m = landmarks.shape[0]
    nys = Nystroem(
        kernel="rbf",
        gamma=1.0 / (2.0 * sigma * sigma),
        n_components=m,
        random_state=seed,
    ).fit(np.asarray(landmarks, dtype=np.float64))
    return NystroemMap(
        sigma=float(sigma),
        nystroem=nys,
        order=np.asarray(nys.component_indices_, dtype=np.intp),
    )


@dataclass
class ApproxQuery:
    """A scored batch on the approximate path: squared distances (q, m) to the landmarks.

    ``features(sigma)`` gives the batch's Nystroem features for one bandwidth (cached, so
    g_s and g_r with the same sigma share them).
    """

    sqdist: np.ndarray
    maps: dict[float, NystroemMap]
    generation: int
    standardised: np.ndarray | None = None
    _features: dict[float, np.ndarray] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return self.sqdist.shape[0]

    def __len__(self) -> int:
        return self.sqdist.shape[0]

    def features(self, sigma: float) -> np.ndarray:
        sigma = float(sigma)
        phi = self._features.get(sigma)
        if phi is None:
            phi = self.maps[sigma].features(self.sqdist)
            phi.flags.writeable = False
            self._features[sigma] = phi
        return phi


@dataclass(frozen=True)
class ApproxLevelSet:
    """A one-class SVM in Nystroem feature space: decision(x) = (phi(x) . w + b), libsvm units.

    ``solver``: ``"dual"``, ``"working_set"`` or ``"subsample"`` (see
    :func:`fit_approx_level_set`). ``membership`` uses the same band as the exact
    :class:`shiv.kernels.LevelSet`.
    """

    rows: np.ndarray
    coef: np.ndarray
    intercept: float
    sigma: float
    nu: float
    tol: float
    solver: str

    def decision(self, query: ApproxQuery) -> np.ndarray:
        return query.features(self.sigma) @ self.coef + self.intercept

    def membership(self, query: ApproxQuery) -> np.ndarray:
        return three_valued(self.decision(query), self.tol)


@dataclass(frozen=True)
class SubsetLevelSet:
    """An exact one-class SVM on a small set of rows, on the approximate path.

    The engine holds no distances between D's rows there, but a set of at most
    ``EXACT_MAX_ROWS`` rows (SHIV's g_r on its misclassified states, or every set at paper
    scale) is solved exactly as on the exact path: its standardised rows' Gram matrix,
    libsvm, the same tol and band; the support vectors' standardised rows are kept so that
    scoring computes exact distances to them only.
    """

    rows: np.ndarray
    support: np.ndarray
    dual_coef: np.ndarray
    intercept: float
    sigma: float
    nu: float
    tol: float
    solver: str = "exact_subset"

    def decision(self, query: ApproxQuery) -> np.ndarray:
        Zq = np.asarray(query.standardised, dtype=np.float64)
        S = self.support
        D = _sqdist_to(Zq, S, np.einsum("ij,ij->i", S, S))
        return _rbf(D, self.sigma) @ self.dual_coef + self.intercept

    def membership(self, query: ApproxQuery) -> np.ndarray:
        return three_valued(self.decision(query), self.tol)


#: Level sets of at most this many rows are solved exactly on the approximate path too.
EXACT_MAX_ROWS = 5000


def fit_subset_level_set(
    Z: np.ndarray, rows: np.ndarray, sigma: float, nu: float
) -> SubsetLevelSet:
    """``OneClassSVM(kernel="precomputed")`` on the exact RBF Gram matrix of rows ``Z``."""
    from shiv.kernels.ocsvm import solver_tol

    Z = np.asarray(Z, dtype=np.float64)
    sq = np.einsum("ij,ij->i", Z, Z)
    D = _sqdist_to(Z, Z, sq)
    np.fill_diagonal(D, 0.0)
    tol = solver_tol(nu, rows.size)
    model = OneClassSVM(kernel="precomputed", nu=nu, tol=tol).fit(_rbf(D, sigma))
    return SubsetLevelSet(
        rows=rows,
        support=Z[model.support_].copy(),
        dual_coef=np.asarray(model.dual_coef_[0], dtype=np.float64),
        intercept=float(model.intercept_[0]),
        sigma=float(sigma),
        nu=float(nu),
        tol=tol,
    )


def _dual(phi: np.ndarray, nu: float, tol: float) -> tuple[np.ndarray, np.ndarray, float]:
    """libsvm's one-class dual on phi phi^T: (support indices, coef w, intercept b)."""
    model = OneClassSVM(kernel="precomputed", nu=min(nu, 1.0), tol=tol).fit(phi @ phi.T)
    alpha = np.asarray(model.dual_coef_[0], dtype=np.float64)
    return model.support_, phi[model.support_].T @ alpha, float(model.intercept_[0])


def fit_approx_level_set(
    phi, rows: np.ndarray, sigma: float, nu: float, seed: int
) -> ApproxLevelSet:
    """One-class SVM (nu) on the Nystroem features ``phi`` (k, m) of engine rows ``rows``
    (or ``phi(idx)`` giving the features of ``rows[idx]``, so a subsample computes only its own).

    Always libsvm's one-class dual (``OneClassSVM(kernel="precomputed")`` on phi phi^T,
    i.e. the linear one-class SVM on the explicit features, tol = ``solver_tol(nu, k)``),
    on at most ``DUAL_MAX_ROWS`` rows at a time (a k x k float64 Gram matrix):

    * ``solver="dual"``, k <= DUAL_MAX_ROWS: on every row, the exact solution for the
      approximated kernel.
    * ``"working_set"``, nu k <= DUAL_MAX_ROWS / 2 (SHIV's g_r, nu_r = 1e-3, on a large
      D_r): decomposition. The dual with alpha = 0 outside a working set W is libsvm's on
      W with nu_W = nu k / |W| (the same total sum(alpha) = nu k); rows outside W with
      decision < -tol violate the KKT conditions and join W (support vectors kept), until
      none does: then it is the exact solution on all k rows (``converged``).
    * ``"subsample"``: nu k support vectors do not fit (g_s, nu = 0.1, on ~10^5 rows): the
      same nu on a seeded random subsample of DUAL_MAX_ROWS rows, an estimate of the same
      density level set (decision rescaled to k rows' units, x k / DUAL_MAX_ROWS).

    (``SGDOneClassSVM`` on the same features was measured and agreed less with the exact
    path: BENCHMARKS.md "Approximate kernels".)
    """
    from shiv.kernels.ocsvm import solver_tol

    k = rows.size
    features_of = phi if callable(phi) else (lambda idx: phi[idx])
    tol = solver_tol(nu, k)
    cap = DUAL_MAX_ROWS
    if not (k > cap and nu * k > cap / 2):
        phi = features_of(np.arange(k))
    result = dict(rows=rows, sigma=float(sigma), nu=float(nu), tol=tol)
    if k <= cap:
        _, coef, b = _dual(phi, nu, tol)
        return ApproxLevelSet(coef=coef, intercept=b, solver="dual", **result)
    rng = np.random.RandomState(seed)
    if nu * k <= cap / 2:
        total = nu * k
        work = np.sort(rng.permutation(k)[:cap])
        for _ in range(50):
            sv, coef, b = _dual(phi[work], total / work.size, tol)
            dec = phi @ coef + b
            outside = np.ones(k, dtype=bool)
            outside[work] = False
            violators = np.flatnonzero(outside & (dec < -tol))
            if violators.size == 0:
                break
            keep = work[sv]
            room = cap - keep.size
            worst = violators[np.argsort(dec[violators], kind="stable")][:room]
            rest = work[np.isin(work, keep, invert=True)]
            pad = rest[: max(0, int(np.ceil(total)) + 1 - keep.size - worst.size)]
            work = np.sort(np.concatenate([keep, worst, pad]))
        return ApproxLevelSet(coef=coef, intercept=b, solver="working_set", **result)
    sub = np.sort(rng.permutation(k)[:cap])
    _, coef, b = _dual(features_of(sub), nu, solver_tol(nu, cap))
    scale = k / cap
    return ApproxLevelSet(coef=coef * scale, intercept=b * scale, solver="subsample", **result)


def _row_hashes(X: np.ndarray, start: int, stop: int) -> np.ndarray:
    """64-bit hashes of rows start..stop of ``X`` as float64 bytes (int64 array)."""
    out = np.empty(stop - start, dtype=np.int64)
    for b in range(start, stop, _CHUNK):
        block = np.ascontiguousarray(X[b : min(b + _CHUNK, stop)], dtype=np.float64)
        for i in range(block.shape[0]):
            out[b - start + i] = hash(block[i].tobytes())
    return out


def _sqdist_to(Z: np.ndarray, L: np.ndarray, sq_l: np.ndarray) -> np.ndarray:
    D = Z @ L.T
    D *= -2.0
    D += np.einsum("ij,ij->i", Z, Z)[:, None]
    D += sq_l[None, :]
    np.maximum(D, 0.0, out=D)
    return D


class NystroemStore:
    """What the engine holds on the approximate path (see the module docstring).

    Rows: n x m squared distances to the landmarks in the engine dtype, one 64-bit hash per
    row (to recognise that a later ``X`` continues D, as the exact path compares rows), the
    standardised landmarks (m x d) and the standardisation. Growth is by rows: appended
    rows are standardised and their m distances computed; only a changed scale (``refit``)
    or D having doubled since the landmarks were drawn recomputes all rows' distances (to
    landmarks drawn anew from the current D), O(n m d), linear in n.
    """

    def __init__(self, n_components: int, seed: int, dtype: np.dtype) -> None:
        self.n_components = n_components
        self.seed = seed
        self.dtype = dtype
        self.n = 0
        self._S = np.empty((0, 0), dtype=dtype)
        self._keys = np.empty(0, dtype=np.int64)
        self.landmarks = np.empty((0, 0))
        self._sq_l = np.empty(0)
        self.landmark_rows = np.empty(0, dtype=np.intp)
        self._landmarks_from = 0
        self.mean = np.empty(0)
        self.scale = np.empty(0)
        self.maps: dict[float, NystroemMap] = {}
        self.recomputes = 0

    @property
    def sqdist(self) -> np.ndarray:
        view = self._S[: self.n]
        view.flags.writeable = False
        return view

    @property
    def nbytes(self) -> int:
        return int(
            self._S[: self.n].nbytes
            + self._keys[: self.n].nbytes
            + self.landmarks.nbytes
            + sum(m.nystroem.normalization_.nbytes for m in self.maps.values())
        )

    def holds_prefix(self, X: np.ndarray) -> bool:
        k = min(X.shape[0], self.n)
        return self.n > 0 and bool(np.array_equal(_row_hashes(X, 0, k), self._keys[:k]))

    def standardise(self, X: np.ndarray) -> np.ndarray:
        from shiv.kernels.standardise import standardise

        return standardise(X, self.mean, self.scale, self.dtype)

    def restart(self, X: np.ndarray, mean: np.ndarray, scale: np.ndarray) -> None:
        """Hold exactly ``X``: landmarks drawn from it, every row's distances computed."""
        self.mean, self.scale = mean, scale
        n = X.shape[0]
        m = min(self.n_components, n)
        self.landmark_rows = np.random.RandomState(self.seed).permutation(n)[:m]
        self.landmarks = self.standardise(X[self.landmark_rows])
        self._sq_l = np.einsum("ij,ij->i", self.landmarks, self.landmarks)
        self._landmarks_from = n
        self.maps = {}
        self._S = np.empty((max(n, 1), m), dtype=self.dtype)
        self._keys = np.empty(max(n, 1), dtype=np.int64)
        self.n = 0
        self._fill(X, 0, n)
        self.recomputes += 1

    def append(self, X: np.ndarray) -> None:
        """Add rows ``self.n:`` of ``X`` (whose leading rows are the held ones)."""
        n_old, n = self.n, X.shape[0]
        if n > self._S.shape[0]:
            cap = max(n, int(1.5 * self._S.shape[0]))
            S = np.empty((cap, self._S.shape[1]), dtype=self.dtype)
            S[:n_old] = self._S[:n_old]
            keys = np.empty(cap, dtype=np.int64)
            keys[:n_old] = self._keys[:n_old]
            self._S, self._keys = S, keys
        self._fill(X, n_old, n)

    def needs_new_landmarks(self, n: int) -> bool:
        """D has doubled since the landmarks were drawn (or has rows for more of them)."""
        return n >= 2 * self._landmarks_from

    def _fill(self, X: np.ndarray, start: int, stop: int) -> None:
        for b in range(start, stop, _CHUNK):
            e = min(b + _CHUNK, stop)
            Z = self.standardise(X[b:e])
            self._S[b:e] = _sqdist_to(Z, self.landmarks, self._sq_l)
            self._keys[b:e] = _row_hashes(X, b, e)
        self.n = stop

    def nystroem_map(self, sigma: float) -> NystroemMap:
        sigma = float(sigma)
        if sigma not in self.maps:
            self.maps[sigma] = fit_nystroem_map(self.landmarks, sigma, self.seed)
        return self.maps[sigma]

    def features(self, sigma: float, rows: np.ndarray | None = None) -> np.ndarray:
        """Nystroem features (k, m) float64 of held rows ``rows`` (all when None)."""
        nmap = self.nystroem_map(sigma)
        if rows is None:
            return nmap.features(self.sqdist)
        out = np.empty((rows.size, nmap.order.size))
        for b in range(0, rows.size, _CHUNK):
            out[b : b + _CHUNK] = nmap.features(self._S[rows[b : b + _CHUNK]])
        return out

    def query(self, X: np.ndarray, generation: int) -> ApproxQuery:
        Zq = self.standardise(X)
        sq = _sqdist_to(Zq, self.landmarks, self._sq_l)
        store = self

        class _Maps(dict):
            def __missing__(self, sigma):
                return store.nystroem_map(sigma)

        return ApproxQuery(sqdist=sq, maps=_Maps(), generation=generation, standardised=Zq)
