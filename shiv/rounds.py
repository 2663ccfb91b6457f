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

from typing import Any

import numpy as np

from shiv.policies import fit_policy
from shiv.selectors.base import Selector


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

    Attributes
    ----------
    policy_ : the policy of the last :meth:`fit_policy`.
    reasons_ : dict of str to bool array, why :meth:`select` flagged each state last time.
    diagnostics_ : dict, what the selector's last fit chose (e.g. SHIV's eps, |D_r|).
    """

    def __init__(self, estimator: Any, selector: Selector, X0: np.ndarray, U0: np.ndarray):
        self.estimator = estimator
        self.selector = selector
        self.X = np.asarray(X0, dtype=np.float64)
        self.U = np.asarray(U0)
        if self.X.ndim != 2 or len(self.U) != len(self.X):
            raise ValueError(
                f"D0 must be states (n, d) with one control each; got X {self.X.shape}, "
                f"U {self.U.shape}"
            )

    def fit_policy(self) -> Any:
        """Step 1 (Eq. 6): fit a fresh clone of the estimator on the current D."""
        self.policy_ = fit_policy(self.estimator, self.X, self.U)
        return self.policy_

    def select(self, states: np.ndarray) -> np.ndarray:
        """Step 2: fit the selector on D with the current policy and return the indices of
        ``states`` (a roll-out, in order) it calls risky, i.e. the ones to label."""
        self.fit_selector()
        return self.flag(states)

    def fit_selector(self) -> Selector:
        """Fit the selector on the current D and policy (the first half of :meth:`select`)."""
        if not hasattr(self, "policy_"):
            raise RuntimeError("call fit_policy() before select(): the selector needs pi_k")
        self.selector.fit(self.X, self.U, self.policy_)
        self.diagnostics_ = dict(getattr(self.selector, "diagnostics", dict)())
        return self.selector

    def flag(self, states: np.ndarray) -> np.ndarray:
        """Indices of ``states`` the fitted selector calls risky (the second half)."""
        self.reasons_ = explain(self.selector, np.asarray(states, dtype=np.float64))
        masks = [np.asarray(m, dtype=bool) for m in self.reasons_.values()]
        return np.flatnonzero(np.logical_or.reduce(masks))

    def aggregate(self, states: np.ndarray, controls: Any) -> None:
        """Add the labelled ``states`` and the supervisor's ``controls`` to D."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, self.X.shape[1])
        controls = np.asarray(controls).reshape(-1, *self.U.shape[1:])
        if len(states) != len(controls):
            raise ValueError(f"{len(states)} states but {len(controls)} controls")
        if len(states):
            self.X = np.vstack([self.X, states])
            self.U = np.concatenate([self.U, controls.astype(self.U.dtype, copy=False)])
