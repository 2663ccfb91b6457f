"""What every query selector is, and the input checks they share (paper Sec. IV-V).

A query selector decides, state by state, whether the learner asks the supervisor for a
label (paper Sec. V, Step 2). It follows scikit-learn conventions: ``__init__`` only
stores parameters, ``fit(X, U, policy)`` learns from the aggregated data set D = (X, U)
and the policy already fitted on it and returns ``self``, and learned state ends in ``_``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted


@runtime_checkable
class Selector(Protocol):
    """What the learner needs of a query selector: any object with these two methods.

    ``fit(X, U, policy)`` learns from D = (X, U) and the policy fitted on it and returns
    the selector; ``is_risky(X)`` says, state by state, whether to ask the supervisor.
    Optional: ``score(X)`` (floats (n,), higher = riskier, with ``is_risky(X) == (score(X) >
    0)``; needed to ask a fixed number of states), ``explain(X)`` (one mask per reason) and
    ``diagnostics()`` (what the fit chose).
    """

    def fit(self, X: np.ndarray, U: np.ndarray, policy: BaseEstimator) -> Selector: ...

    def is_risky(self, X: np.ndarray) -> np.ndarray: ...


class QuerySelector(BaseEstimator):
    """Base class: ``fit(X, U, policy) -> self``, ``score(X) -> float array (n,)`` and
    ``is_risky(X) -> bool array (n,)``, with ``is_risky(X) == (score(X) > 0)``.

    A subclass implements ``fit`` and ``score``; ``is_risky`` thresholds the score at 0, so
    the identity holds by construction. A score is built with :func:`signed_score` from the
    selector's own rule (the exact mask) and a continuous risk value, so that the native
    decision, not a floating-point subtraction, decides the sign.

    A selector whose constructor takes ``engine=`` gets the run's shared
    :class:`shiv.kernels.KernelEngine`; one that takes ``random_state=`` a seed derived from
    the run's seed.
    """

    #: Why a state can be flagged; :meth:`explain` returns one mask per name.
    flag_reasons: tuple[str, ...] = ("risky",)
    #: How a figure or a person reads each of ``flag_reasons``, in the same order.
    flag_labels: tuple[str, ...] = ("risky",)
    #: The kinds of policy it works with (``"classifier"``: discrete controls, ``"regressor"``:
    #: continuous ones); the application lists the methods that fit a domain from it.
    policy_kinds: tuple[str, ...] = ("classifier", "regressor")

    def fit(self, X: np.ndarray, U: np.ndarray, policy: BaseEstimator) -> QuerySelector:
        """Learn which states are risky from D = (X, U) and the policy fitted on it."""
        raise NotImplementedError

    def check_params(self) -> None:
        """Raise :class:`shiv.params.InvalidParameterError` if a parameter is out of range.

        ``fit`` calls it first; it looks at the parameters only, so whoever builds a
        selector from settings (the application, from its config) can call it to report a
        bad value before any data exist. This selector has no parameters to check.
        """

    def score(self, X: np.ndarray) -> np.ndarray:
        """Risk score (n,) float64: higher = riskier; > 0 exactly where the selector's own
        rule flags the state."""
        raise NotImplementedError

    def is_risky(self, X: np.ndarray) -> np.ndarray:
        """Boolean array (n,): True where the supervisor should be asked (``score(X) > 0``)."""
        return np.asarray(self.score(X)) > 0

    def explain(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Why each state of ``X`` is flagged: one boolean mask (n,) per ``flag_reasons``.

        The masks are mutually exclusive and their union is ``is_risky(X)``, so a run can
        report what share of the queries each reason caused (a user sees *why* it asked).
        A selector with a single reason returns ``is_risky`` under that name.
        """
        return {self.flag_reasons[0]: np.asarray(self.is_risky(X), dtype=bool)}

    def diagnostics(self) -> dict[str, float]:
        """Numbers the last fit chose (e.g. SHIV's eps and |D_r|); empty if there are none."""
        return {}

    def _check_fitted(self, attribute: str) -> None:
        check_is_fitted(
            self, attribute, msg="This %(name)s is not fitted yet; call fit(X, U, policy) first"
        )


#: The score of a flagged state whose continuous risk value is exactly 0 (on the rule's edge).
SMALLEST_POSITIVE = float(np.nextafter(0.0, 1.0))


def signed_score(risky: np.ndarray, value: np.ndarray) -> np.ndarray:
    """A score whose sign is the rule ``risky`` and whose size is ``value`` (higher = riskier).

    ``value`` is a continuous risk value that is > 0 where the rule flags a state and <= 0
    elsewhere, up to rounding (e.g. alpha - distance, or d_s(x) - tol). Where the two agree
    (always, but at the rule's edge or after rounding) the score is ``value``; a flagged state
    whose value is <= 0 scores :data:`SMALLEST_POSITIVE`, an unflagged one whose value is > 0
    scores 0. So ``(signed_score(risky, value) > 0) == risky`` exactly, and the order of the
    scores is the order of ``value`` except across those edge states.
    """
    risky = np.asarray(risky, dtype=bool)
    value = np.asarray(value, dtype=np.float64)
    return np.where(risky, np.maximum(value, SMALLEST_POSITIVE), np.minimum(value, 0.0))


def check_states(X: np.ndarray, name: str = "X", n_features: int | None = None) -> np.ndarray:
    """``X`` as a finite, non-empty 2-D float array, optionally with ``n_features`` columns."""
    X = np.asarray(X)
    if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array (n, d), got shape {X.shape}")
    if not np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.complexfloating):
        raise ValueError(f"{name} must hold real numbers, got dtype {X.dtype}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values")
    if n_features is not None and X.shape[1] != n_features:
        raise ValueError(
            f"{name} has {X.shape[1]} features but the selector was fitted on {n_features}"
        )
    return X


def check_training_data(
    X: np.ndarray, U: np.ndarray, policy: BaseEstimator
) -> tuple[np.ndarray, np.ndarray]:
    """Validate D = (X, U) and that ``policy`` is a fitted scikit-learn estimator."""
    X = check_states(X)
    U = np.asarray(U)
    if U.ndim == 0 or U.shape[0] != X.shape[0]:
        raise ValueError(
            f"U must have one control per state: X has {X.shape[0]} rows, U has shape {U.shape}"
        )
    if not hasattr(policy, "predict"):
        raise TypeError(
            f"policy must be a fitted scikit-learn estimator with predict(), "
            f"got {type(policy).__name__}"
        )
    try:
        check_is_fitted(policy)
    except NotFittedError as err:
        raise NotFittedError(
            f"policy {type(policy).__name__} is not fitted; fit it on (X, U) before the selector"
        ) from err
    return X, U
