"""Measuring a policy apart from learning: evaluation episodes and the audit of a roll-out.

Neither feeds the learner: evaluation episodes start from states of their own (seeds from
:func:`evaluation_seeds`, a stream no learning roll-out uses), and the audit's labels never
enter D nor count as queries. They answer what the learning roll-out alone cannot: how good
pi_k is beyond one roll-out's luck, and whether the states a selector asks about are the
ones where the policy is truly wrong (the question behind paper Sec. VI-B, Fig. 6).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.base import is_classifier

from shiv.policies.losses import as_class_labels, as_control_matrix, l2_errors
from shiv.rollout import Trajectory, is_policy_controller, policy_controller, run_episodes
from shiv.seeding import derive_seed
from shiv.selectors.shiv_selector import allowable_loss
from shiv.supervisor import Supervisor

#: ``reset`` options of an evaluation episode: an env may draw its start from the whole
#: task (driving: anywhere along the lap, where a learning roll-out starts at one place).
EVALUATION_OPTIONS = {"evaluation": True}


@dataclass(frozen=True)
class Evaluation:
    """A controller's cost over evaluation episodes: ``mean``, its standard error ``se``
    (NaN for one episode), the per-episode ``costs`` and ``extras``, the mean over the
    episodes of each number the env reports per episode (``env.episode_measures()``,
    e.g. grasping's ``success_rate`` and ``knocked``)."""

    mean: float
    se: float
    costs: np.ndarray = field(repr=False)
    extras: dict[str, float] = field(default_factory=dict)


def evaluation_seeds(seed: int, episodes: int) -> list[int]:
    """The reset seeds of a run's ``episodes`` evaluation episodes: a stream of their own
    (purpose ``"evaluation"``), so their start states are never a learning roll-out's."""
    return [derive_seed(seed, "evaluation", i) for i in range(int(episodes))]


def evaluate(env: Any, controller: Any, episodes: int, horizon: int, seed: int) -> Evaluation:
    """Mean cost of ``controller`` over ``episodes`` episodes of up to ``horizon`` steps.

    ``controller`` is a fitted policy (anything with ``predict``) or a function from the
    observation to a control. Episode i resets ``env`` with ``evaluation_seeds(seed,
    episodes)[i]``: the same start states for every iteration and method of run ``seed``
    (so curves are paired across iterations), drawn by the env's ``reset`` (driving: other
    start poses on the same track; grasping: other target draws in the same clutter;
    needle: other start poses around the trial's). Only the costs and measures are kept
    (:func:`shiv.rollout.run_episodes`: no snapshots); with a policy or its
    :func:`~shiv.rollout.policy_controller` (a function of the observation alone) an env
    that offers :meth:`~shiv.domains.base.ShivEnv.lockstep_episodes` runs them side by
    side, with the same costs.
    """
    act: Callable[[np.ndarray], Any] = (
        policy_controller(controller) if hasattr(controller, "predict") else controller
    )
    seeds = evaluation_seeds(seed, episodes)
    outcomes = None
    lockstep = getattr(env, "lockstep_episodes", None)
    if callable(lockstep) and is_policy_controller(act):
        outcomes = lockstep(act, horizon, seeds, EVALUATION_OPTIONS)
    if outcomes is None:
        outcomes = run_episodes(env, act, horizon, seeds, EVALUATION_OPTIONS)
    costs = [cost for cost, _ in outcomes]
    extras = [measures for _, measures in outcomes]
    costs_array = np.asarray(costs, dtype=np.float64)
    se = (
        float(np.std(costs_array, ddof=1) / np.sqrt(costs_array.size))
        if costs_array.size > 1
        else float("nan")
    )
    names = list(extras[0]) if extras else []
    means = {name: float(np.mean([e[name] for e in extras])) for name in names}
    return Evaluation(float(np.mean(costs_array)), se, costs_array, means)


def supervisor_evaluation(env: Any, episodes: int, horizon: int, seed: int) -> Evaluation:
    """C_sup measured like a policy: the supervisor drives the same evaluation episodes."""
    return evaluate(env, lambda _obs: env.expert_action(), episodes, horizon, seed)


def evaluation_measures(evaluation: Evaluation) -> dict[str, float]:
    """An evaluation as result columns: ``eval_cost``, ``eval_cost_se``, ``eval_<extra>``."""
    return {
        "eval_cost": evaluation.mean,
        "eval_cost_se": evaluation.se,
        **{f"eval_{name}": value for name, value in evaluation.extras.items()},
    }


def _share(values: np.ndarray, within: np.ndarray) -> float:
    """Mean of the boolean ``values`` over the states ``within`` (NaN when there are none)."""
    within = np.asarray(within, dtype=bool)
    return float(np.mean(values[within])) if within.any() else float("nan")


def truly_risky(policy: Any, controls: Any, labels: Any, train_loss: np.ndarray) -> np.ndarray:
    """Where the policy's control differs from the supervisor's label beyond eps (n,).

    The rule of Eq. 4 with the paper's eps (Sec. VI-A): a classifier's control is wrong when
    it is not the supervisor's (0-1 loss above eps = 0); a regressor's when its L2 error
    ||pi(x) - u~|| exceeds eps = the median L2 error of the same policy on the D it was
    fitted on (``train_loss``), i.e. the states SHIV's Eq. 4 would put in D_r had they been
    in D. The same rule for every selector, so risky rates compare across selectors.
    """
    n = len(labels)
    classifier = is_classifier(policy)
    if classifier:
        loss = (
            as_class_labels(np.asarray(controls), n, "controls")
            != as_class_labels(np.asarray(labels), n, "labels")
        ).astype(np.float64)
    else:
        loss = l2_errors(as_control_matrix(controls, n), as_control_matrix(labels, n))
    return loss > allowable_loss(None, train_loss, classifier)


def audit(
    env: Any,
    policy: Any,
    trajectory: Trajectory,
    train_loss: np.ndarray,
    asked: np.ndarray,
    reasons: dict[str, np.ndarray],
    labels: list[Any] | None = None,
) -> dict[str, float]:
    """Label every state of ``trajectory`` for the record and score the selection.

    ``env``'s scripted supervisor labels every roll-out state (a private
    :class:`~shiv.supervisor.Supervisor`: the run's supervisor and its query count are not
    touched, nothing enters D); ``trajectory.controls`` are the policy's own controls
    (beta = 0). Returns ``audit_risky_rate`` (share of the roll-out's states that are truly
    risky, :func:`truly_risky`), ``audit_recall`` (share of the truly risky states among
    the ``asked`` steps; NaN when none is risky) and ``audit_precision_<reason>`` (share of
    truly risky states among those each flag reason flagged; NaN when it flagged none).
    ``labels``: the supervisor's labels of every roll-out state when they are known already
    (e.g. iteration 0's, shared by every method of a seed); None: labelled here.
    """
    if labels is None:
        labels = Supervisor(env).label(trajectory.snapshots)
    risky = truly_risky(policy, trajectory.controls, labels, train_loss)
    was_asked = np.zeros(len(trajectory), dtype=bool)
    was_asked[np.asarray(asked, dtype=int)] = True
    measures = {
        "audit_risky_rate": float(np.mean(risky)),
        "audit_recall": _share(was_asked, risky),
    }
    for reason, mask in reasons.items():
        measures[f"audit_precision_{reason}"] = _share(risky, mask)
    return measures
