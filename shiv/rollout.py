"""Roll a controller out in a domain and keep what the learner needs (paper Sec. V-B)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import sparse
from sklearn.linear_model import LogisticRegression
from sklearn.svm import LinearSVC

from shiv.domains.base import ShivEnv


@dataclass
class Trajectory:
    """The states a roll-out visited, as features and as restorable snapshots.

    ``snapshots[t]`` is the state before control t; ``final_snapshot`` the state after the
    last control (where the cost is measured), so a picture can show where the roll-out
    ended.
    """

    features: np.ndarray
    snapshots: list[Any] = field(repr=False)
    controls: list[Any] = field(repr=False)
    cost: float
    final_snapshot: Any = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.snapshots)


def rollout(
    env: ShivEnv,
    act: Callable[[np.ndarray], Any],
    horizon: int,
    seed: int,
    options: dict[str, Any] | None = None,
) -> Trajectory:
    """Run ``act`` (features -> control) for up to ``horizon`` steps from ``reset(seed)``.

    Records the features and a snapshot of every state *before* its control is applied, so
    each recorded state can be restored and labelled by the supervisor afterwards.
    ``options`` go to ``reset`` (e.g. ``{"evaluation": True}``: see :class:`ShivEnv`).
    """
    obs, _ = env.reset(seed=seed) if options is None else env.reset(seed=seed, options=options)
    features, snapshots, controls = [], [], []
    for _ in range(horizon):
        snapshots.append(env.get_state())
        features.append(np.asarray(obs, dtype=np.float64))
        control = act(obs)
        controls.append(control)
        obs, _, terminated, truncated, _ = env.step(control)
        if terminated or truncated:
            break
    cost = float(env.episode_cost())
    return Trajectory(np.stack(features), snapshots, controls, cost, env.get_state())


#: Linear classifiers whose ``predict`` is scikit-learn's linear one (``LinearClassifierMixin``:
#: ``classes_`` at the arg-max of ``X @ coef_.T + intercept_``, or at ``score > 0`` with two
#: classes), which :func:`policy_controller` computes itself for one state.
LINEAR_CLASSIFIERS = (LinearSVC, LogisticRegression)


def policy_controller(policy: Any) -> Callable[[np.ndarray], Any]:
    """Wrap a fitted scikit-learn estimator as a controller of one state at a time.

    For the linear classifiers of :data:`LINEAR_CLASSIFIERS` (the driving domain's policy)
    the controller does scikit-learn's arithmetic itself: the same product, sum and
    comparison on the same arrays, so the same control, without the input validation that
    costs about twenty times the product for a single state (most of a driving roll-out's
    policy time). Any other estimator is called through ``predict``.
    """
    if type(policy) in LINEAR_CLASSIFIERS and not sparse.issparse(policy.coef_):
        return _linear_controller(policy.coef_.T, policy.intercept_, policy.classes_)

    def act(obs: np.ndarray) -> Any:
        return policy.predict(np.asarray(obs, dtype=np.float64)[None, :])[0]

    return act


def _linear_controller(
    coef_t: np.ndarray, intercept: np.ndarray, classes: np.ndarray
) -> Callable[[np.ndarray], Any]:
    """``LinearClassifierMixin.predict`` for one state (``coef_t`` is ``coef_.T``)."""
    binary = coef_t.shape[1] == 1

    def act(obs: np.ndarray) -> Any:
        x = np.asarray(obs, dtype=np.float64)[None, :]
        if not np.isfinite(x).all():
            raise ValueError("the state's features contain NaN or infinity")
        scores = x @ coef_t + intercept
        index = int(scores[0, 0] > 0) if binary else int(np.argmax(scores[0]))
        return classes[index]

    return act
