"""Dataset aggregation one round at a time (paper Sec. V), for loops you drive yourself.

:class:`shiv.learner.OnlineLearner` runs the closed loop on a simulated domain. A real robot,
a person at a keyboard or an outer training loop instead needs the rounds as separate
steps, as ``imitation``'s ``DAggerTrainer`` offers them::

    rounds = LearningRounds(estimator, SHIV(sigma=2, sigma_r=1), X0, U0)
    for _ in range(10):
        policy = rounds.fit_policy()            # Step 1 (Eq. 6): pi_k on D_k
        states = my_rollout(policy)             # beta = 0: the policy drives alone
        ask = rounds.select(states)             # Step 2: which states are risky (Eq. 5)
        rounds.aggregate(states[ask], my_supervisor(states[ask]))   # D_{k+1}

Nothing here rolls out or labels: those are the caller's, so any environment, supervisor and
scikit-learn estimator work.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from shiv.params import check_int, check_real
from shiv.policies import fit_policy

if TYPE_CHECKING:
    from shiv.selectors.base import Selector

#: Storage precisions of D. float64 (the default) holds every state as the learner receives
#: it; float32 halves D (0.81 GB instead of 1.6 GB at 10^5 x 2,025) and is exact for
#: environments that observe float32 (the driving domain's HOG), lossy for float64 ones.
STORAGE_DTYPES = ("float64", "float32")
#: Growth factor of a full buffer (amortised O(1) copies per appended row).
_GROWTH = 1.5
_MIN_HEADROOM = 1024


class RowBuffer:
    """Rows appended in place to a preallocated array: D's storage (paper Sec. V, Step 2).

    ``np.vstack`` at every aggregation copies all of D each round (and briefly holds it
    twice); here rows are written into spare capacity and the array is reallocated only
    when full, to ``max(1.5 x capacity, needed + 1,024)`` rows. ``capacity`` reserves rows
    up front (e.g. the learner's |D0| + iterations x horizon, an upper bound on |D|): the
    unused part is address space never written, hence not resident. The values held do not
    depend on the capacity or on how appends are batched; ``view()`` is the filled part,
    read-only (C-contiguous: a leading-axis slice of a C-contiguous array), and the same
    object until the next append, as an array attribute would be: scikit-learn takes
    shortcuts when it is handed one array twice (``euclidean_distances(X, X)`` zeroes the
    diagonal when ``Y is X``, e.g. a kernel policy predicting its own training set), so a
    fresh view per access would change results in the last bits.
    """

    def __init__(self, first: np.ndarray, dtype: Any = None, capacity: int = 0) -> None:
        first = np.asarray(first, dtype=dtype)
        self._n = first.shape[0]
        self._data = np.empty((max(int(capacity), self._n), *first.shape[1:]), dtype=first.dtype)
        self._data[: self._n] = first
        self._view: np.ndarray | None = None

    @property
    def capacity(self) -> int:
        """Rows the buffer holds before it must reallocate."""
        return self._data.shape[0]

    @property
    def dtype(self) -> np.dtype:
        return self._data.dtype

    def __len__(self) -> int:
        return self._n

    def view(self) -> np.ndarray:
        """The rows appended so far (n, ...), a read-only view valid until the next append."""
        if self._view is None:
            self._view = self._data[: self._n]
            self._view.flags.writeable = False
        return self._view

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the filled rows only (the reserved rest was never written) and the capacity."""
        return {"rows": self._data[: self._n], "capacity": self.capacity}

    def __setstate__(self, state: dict[str, Any]) -> None:
        rows = state["rows"]
        self._n = rows.shape[0]
        self._data = np.empty((max(int(state["capacity"]), self._n), *rows.shape[1:]), rows.dtype)
        self._data[: self._n] = rows
        self._view = None

    def truncate(self, n: int) -> None:
        """Keep the first ``n`` rows (an interrupted round's appends undone)."""
        if not 0 <= n <= self._n:
            raise ValueError(f"truncate: {n} rows of a buffer holding {self._n}")
        self._n = int(n)
        self._view = None

    def append(self, rows: np.ndarray) -> None:
        """Append ``rows`` (k, ...) cast to the buffer's dtype."""
        rows = np.asarray(rows).reshape(-1, *self._data.shape[1:])
        need = self._n + rows.shape[0]
        if need > self.capacity:
            grown = max(int(self.capacity * _GROWTH), need + _MIN_HEADROOM)
            data = np.empty((grown, *self._data.shape[1:]), dtype=self._data.dtype)
            data[: self._n] = self._data[: self._n]
            self._data = data
        self._data[self._n : need] = rows
        self._n = need
        self._view = None


#: The flag reason of states a budget asks although the selector's own rule would not.
BUDGET_REASON = "budget"


def reported_reasons(selector: Any, budget: float | None = None) -> tuple[str, ...]:
    """The flag reasons a round reports (``reasons_``): the selector's, plus
    :data:`BUDGET_REASON` under a budget (``budget``: a share, a number of labels, or None
    for the selector's own rule)."""
    own = tuple(getattr(selector, "flag_reasons", ("risky",)))
    return own if budget is None else (*own, BUDGET_REASON)


def _check_ranks(selector: Any, what: str) -> None:
    """One line if ``selector`` has no ``score`` to rank the roll-out's states by."""
    if not callable(getattr(selector, "score", None)):
        raise TypeError(
            f"{what} needs a selector with score(X) (higher = riskier) to rank the roll-out's "
            f"states; {type(selector).__name__} has none"
        )


def check_budget(budget: Any, selector: Any) -> float | None:
    """``budget`` as a float in (0, 1] (or None); one line if the selector cannot rank."""
    if budget is None:
        return None
    budget = check_real(budget, "budget", low=0.0, high=1.0, closed="right")
    _check_ranks(selector, f"budget={budget:g}")
    return budget


def check_budget_labels(budget_labels: Any, selector: Any, budget: Any = None) -> int | None:
    """``budget_labels`` as an int >= 1 (or None); one line if the selector cannot rank, or
    if a share ``budget`` is given as well (a round asks one or the other)."""
    if budget_labels is None:
        return None
    if budget is not None:
        raise ValueError(
            f"budget={budget!r} and budget_labels={budget_labels!r}: give one, a share of each "
            "roll-out (budget) or a number of labels per iteration (budget_labels)"
        )
    budget_labels = check_int(budget_labels, "budget_labels", low=1)
    _check_ranks(selector, f"budget_labels={budget_labels}")
    return budget_labels


def budget_size(n_states: int, budget: float | None, budget_labels: int | None) -> int:
    """How many of a roll-out's ``n_states`` states a budget asks: round(b x T) for a share
    b (round half to even, as :class:`shiv.selectors.RandomQuery`'s ``rate``), min(n, T) for
    n labels per iteration."""
    if budget_labels is not None:
        return min(int(budget_labels), int(n_states))
    return int(round(float(budget) * n_states))


def top_scores(scores: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices (in order) of the ``n`` highest ``scores``, ties broken by a random order
    drawn from ``rng``."""
    scores = np.asarray(scores, dtype=np.float64)
    if np.isnan(scores).any():
        raise ValueError("the selector's score(X) returned NaN; scores must be numbers")
    order = np.lexsort((rng.permutation(scores.size), -scores))
    return np.sort(order[:n])


def explain(selector: Selector, X: np.ndarray) -> dict[str, np.ndarray]:
    """The selector's flag reasons for ``X`` (``{"risky": is_risky(X)}`` if it has none)."""
    if hasattr(selector, "explain"):
        return selector.explain(X)
    return {"risky": np.asarray(selector.is_risky(X), dtype=bool)}


class LearningRounds:
    """D = (X, U), the policy fitted on it, and the selector that picks what to label next.

    Parameters
    ----------
    estimator : scikit-learn estimator
        The policy class; each round fits a fresh clone of it on D (Eq. 6).
    selector : Selector
        ``fit(X, U, policy) -> self`` and ``is_risky(X) -> bool array`` (e.g.
        :class:`shiv.selectors.SHIV`; :class:`shiv.selectors.AskAlways` gives DAgger).
    X0, U0 : arrays
        The demonstrations D0: states (n, d) and the supervisor's controls (n,) or (n, k).
    dtype : "float64" (default) or "float32"
        Storage precision of the states of D (:data:`STORAGE_DTYPES`); the controls keep
        U0's dtype. float64 keeps the paper pipeline's values; float32 halves D for long
        runs (``scale=long``), exact when the environment observes float32.
    capacity : int, default 0
        Rows of D to reserve up front (a hint: D grows past it by reallocating).

    ``X`` and ``U`` are read-only views of :class:`RowBuffer` storage, valid until the
    next :meth:`aggregate`.

    Attributes
    ----------
    policy_ : the policy of the last :meth:`fit_policy`.
    reasons_ : dict of str to bool array, why :meth:`select` flagged each state last time.
    diagnostics_ : dict, what the selector's last fit chose (e.g. SHIV's eps, |D_r|).
    """

    def __init__(
        self,
        estimator: Any,
        selector: Selector,
        X0: np.ndarray,
        U0: np.ndarray,
        *,
        dtype: str = "float64",
        capacity: int = 0,
    ):
        if str(dtype) not in STORAGE_DTYPES:
            raise ValueError(f"dtype must be one of {STORAGE_DTYPES}, got {dtype!r}")
        self.estimator = estimator
        self.selector = selector
        X0, U0 = np.asarray(X0), np.asarray(U0)
        if X0.ndim != 2 or len(U0) != len(X0):
            raise ValueError(
                f"D0 must be states (n, d) with one control each; got X {X0.shape}, U {U0.shape}"
            )
        self._X = RowBuffer(X0, np.dtype(str(dtype)), capacity)
        self._U = RowBuffer(U0, None, capacity)
        self._n0 = len(X0)

    @property
    def X(self) -> np.ndarray:
        """The states of D (n, d), read-only, in the storage ``dtype``."""
        return self._X.view()

    @property
    def U(self) -> np.ndarray:
        """The supervisor's controls of D (n,) or (n, k), read-only."""
        return self._U.view()

    def fit_policy(self) -> Any:
        """Step 1 (Eq. 6): fit a fresh clone of the estimator on the current D."""
        name = "D0" if len(self.X) == getattr(self, "_n0", -1) else "D"
        self.policy_ = fit_policy(self.estimator, self.X, self.U, name=name)
        return self.policy_

    def select(
        self,
        states: np.ndarray,
        budget: float | None = None,
        random_state: Any = None,
        *,
        budget_labels: int | None = None,
    ) -> np.ndarray:
        """Step 2: fit the selector on D with the current policy and return the indices of
        ``states`` (a roll-out, in order) it calls risky, i.e. the ones to label (see
        :meth:`flag` for ``budget`` and ``budget_labels``)."""
        self.fit_selector()
        return self.flag(states, budget, random_state, budget_labels=budget_labels)

    def fit_selector(self) -> Selector:
        """Fit the selector on the current D and policy (the first half of :meth:`select`)."""
        if not hasattr(self, "policy_"):
            raise RuntimeError("call fit_policy() before select(): the selector needs pi_k")
        self.selector.fit(self.X, self.U, self.policy_)
        self.diagnostics_ = dict(getattr(self.selector, "diagnostics", dict)())
        return self.selector

    def flag(
        self,
        states: np.ndarray,
        budget: float | None = None,
        random_state: Any = None,
        *,
        budget_labels: int | None = None,
    ) -> np.ndarray:
        """Indices of ``states`` to label, from the fitted selector (the second half).

        ``budget=None``: the states the selector's own rule flags. ``budget=b`` in (0, 1]:
        the ``round(b x T)`` highest-scoring of the T states (``selector.score``; round half
        to even, as :class:`shiv.selectors.RandomQuery`'s ``rate``), ties broken by a random
        order from ``random_state`` (an int seed or a Generator). ``budget_labels=n`` (an
        int >= 1, instead of ``budget``): the ``min(n, T)`` highest-scoring, ties broken the
        same way, so every selector asks the same number of labels per round also where
        episodes end early and roll-outs differ in length. ``reasons_`` then keeps each
        picked state under the reason the selector's own rule gives it, and picked states
        that rule would not flag under :data:`BUDGET_REASON`, so the reasons stay mutually
        exclusive and their union is exactly the states picked.
        """
        states = np.asarray(states, dtype=np.float64)
        reasons = {k: np.asarray(m, dtype=bool) for k, m in explain(self.selector, states).items()}
        flagged = np.logical_or.reduce(list(reasons.values()))
        budget_labels = check_budget_labels(budget_labels, self.selector, budget)
        budget = check_budget(budget, self.selector)
        if budget is None and budget_labels is None:
            self.reasons_ = reasons
            return np.flatnonzero(flagged)
        n = budget_size(len(states), budget, budget_labels)
        scores = np.asarray(self.selector.score(states))
        if scores.shape != (len(states),):
            raise ValueError(
                f"{type(self.selector).__name__}.score returned shape {scores.shape} for "
                f"{len(states)} states; it must give one number per state"
            )
        picked = top_scores(scores, n, np.random.default_rng(random_state))
        chosen = np.zeros(len(states), dtype=bool)
        chosen[picked] = True
        self.reasons_ = {k: m & chosen for k, m in reasons.items()}
        self.reasons_[BUDGET_REASON] = chosen & ~flagged
        return picked

    def rewind(self, n: int) -> None:
        """Undo aggregations: D keeps its first ``n`` states (the learner's checkpoint on
        Ctrl-C drops the round that was under way)."""
        self._X.truncate(n)
        self._U.truncate(n)

    def aggregate(self, states: np.ndarray, controls: Any) -> None:
        """Add the labelled ``states`` (m, d) and the supervisor's ``controls`` to D.

        ``controls`` has U's shape per row: (m,) for scalar controls, (m, k) for vectors
        ((m, 1) is accepted for scalars). A single state may be given as (d,).
        """
        d, control_shape = self.X.shape[1], self.U.shape[1:]
        states = np.asarray(states)
        if states.size == 0 and np.size(controls) == 0:
            return
        if states.ndim == 1 and states.size == d:
            states = states[None, :]
        if states.ndim != 2 or states.shape[1] != d:
            raise ValueError(
                f"aggregate: states must be rows of D's {d} features, shape (m, {d}); "
                f"got shape {states.shape}"
            )
        controls = np.asarray(controls)
        expected = (len(states), *control_shape)
        if controls.shape != expected:
            if controls.size != int(np.prod(expected)):
                raise ValueError(
                    f"aggregate: {len(states)} states need controls of shape {expected} like "
                    f"D's, got shape {controls.shape}"
                )
            controls = controls.reshape(expected)
        if len(states):
            self._X.append(states)
            self._U.append(controls)
