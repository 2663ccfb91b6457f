"""Roll a controller out in a domain and keep what the learner needs (paper Sec. V-B)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import sparse
from sklearn.kernel_ridge import KernelRidge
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


def run_episodes(
    env: ShivEnv,
    act: Callable[[np.ndarray], Any],
    horizon: int,
    seeds: Sequence[int],
    options: dict[str, Any] | None = None,
) -> list[tuple[float, dict[str, float]]]:
    """Each episode's cost and ``episode_measures()``, one episode per seed, and nothing else.

    The episodes of :func:`rollout` (the same ``reset``, ``act`` and ``step`` calls in the
    same order, so the same costs) without what only a learning roll-out reads: no
    snapshot (``get_state``) and no copy of the features per step. An evaluation episode
    is read for its cost alone (:func:`shiv.evaluation.evaluate`).
    """
    measures = getattr(env, "episode_measures", dict)
    outcomes = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed) if options is None else env.reset(seed=seed, options=options)
        for _ in range(horizon):
            obs, _, terminated, truncated, _ = env.step(act(obs))
            if terminated or truncated:
                break
        outcomes.append((float(env.episode_cost()), dict(measures())))
    return outcomes


#: Linear classifiers whose ``predict`` is scikit-learn's linear one (``LinearClassifierMixin``:
#: ``classes_`` at the arg-max of ``X @ coef_.T + intercept_``, or at ``score > 0`` with two
#: classes), which :func:`policy_controller` computes itself for one state.
LINEAR_CLASSIFIERS = (LinearSVC, LogisticRegression)


def policy_controller(policy: Any) -> Callable[[np.ndarray], Any]:
    """Wrap a fitted scikit-learn estimator as a controller of one state at a time.

    For the linear classifiers of :data:`LINEAR_CLASSIFIERS` (the driving domain's policy)
    and for ``KernelRidge(kernel="rbf")`` (the needle's and grasping's) the controller does
    scikit-learn's arithmetic itself: the same operations in the same order on the same
    arrays, so the same control, without the input validation that costs many times the
    arithmetic for a single state (``benchmarks/bench_controller.py``).
    Any other estimator is called through ``predict``. Build it once per fitted policy: for
    ``KernelRidge`` building it costs twelve ``predict`` calls (the check below). The
    controller is a function of the observation alone (:func:`is_policy_controller`).
    """
    if type(policy) in LINEAR_CLASSIFIERS and not sparse.issparse(policy.coef_):
        act = _linear_controller(policy.coef_.T, policy.intercept_, policy.classes_)
    else:
        act = _rbf_kernel_ridge_controller(policy) or _predict_controller(policy)
    act.observation_only = True  # type: ignore[attr-defined]
    return act


def _predict_controller(policy: Any) -> Callable[[np.ndarray], Any]:
    """Any fitted estimator's ``predict`` on one state."""

    def act(obs: np.ndarray) -> Any:
        return policy.predict(np.asarray(obs, dtype=np.float64)[None, :])[0]

    return act


def is_policy_controller(act: Any) -> bool:
    """Whether ``act`` came from :func:`policy_controller`: a function of the observation
    alone, which episodes run side by side may call in any order
    (:meth:`shiv.domains.base.ShivEnv.lockstep_episodes`); an arbitrary callable may read
    the env (the supervisor's does)."""
    return getattr(act, "observation_only", False) is True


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


def _rbf_kernel_ridge_controller(policy: Any) -> Callable[[np.ndarray], Any] | None:
    """``KernelRidge.predict`` with the RBF kernel for one state, or None for another model.

    It computes what ``predict`` does: ``rbf_kernel``'s squared distances as
    ``euclidean_distances`` forms them (``-2 x X_fit^T``, plus the squared norms of x and of
    the fitted rows, clipped at 0), times ``-gamma``, exponentiated, then ``K @ dual_coef_``
    by ``np.dot``; the fitted rows' norms are computed once. Before it is used it must give
    ``predict``'s values bit for bit on a few fitted states and their neighbours, so a
    scikit-learn release that orders these operations otherwise gets ``predict`` instead.
    """
    if type(policy) is not KernelRidge or policy.kernel != "rbf" or policy.kernel_params:
        return None
    X_fit, dual = policy.X_fit_, policy.dual_coef_
    if sparse.issparse(X_fit) or X_fit.dtype != np.float64:
        return None
    gamma = 1.0 / X_fit.shape[1] if policy.gamma is None else policy.gamma
    fit_norms = np.einsum("ij,ij->i", X_fit, X_fit)[np.newaxis, :]

    def values(x: np.ndarray) -> np.ndarray:
        K = -2 * (x @ X_fit.T)
        K += np.einsum("ij,ij->i", x, x)[:, np.newaxis]
        K += fit_norms
        np.maximum(K, 0, out=K)
        K *= -gamma
        np.exp(K, out=K)
        return np.dot(K, dual)

    probes = np.concatenate([X_fit[:4], X_fit[:4] + 0.1, X_fit[:4] * 1.5 - 0.3])
    if not all(np.array_equal(values(p[None, :]), policy.predict(p[None, :])) for p in probes):
        return None

    def act(obs: np.ndarray) -> Any:
        x = np.asarray(obs, dtype=np.float64)[None, :]
        if not np.isfinite(x).all():
            raise ValueError("the state's features contain NaN or infinity")
        return values(x)[0]

    return act
