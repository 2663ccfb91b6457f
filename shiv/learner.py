"""The online learner of paper Sec. V: DAgger when the selector asks always, SHIV otherwise.

Each iteration k fits pi_k on D_k (Step 1, Eq. 6), rolls pi_k out without mixing in the
supervisor (beta = 0, footnote 1), records its cost, asks the supervisor about the states
the selector calls risky and aggregates them into D_{k+1} (Step 2). Iteration 0 is the
policy trained on D0 alone; the roll-out of the last iteration is evaluated, not labelled.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from shiv.domains.base import ShivEnv
from shiv.policies.losses import surrogate_loss
from shiv.rollout import Trajectory, policy_controller, rollout
from shiv.rounds import LearningRounds
from shiv.seeding import derive_seed
from shiv.selectors.base import Selector
from shiv.supervisor import LabelRequest, Supervisor, stack_controls

log = logging.getLogger(__name__)


@dataclass
class IterationResult:
    """What one iteration measured; ``states_labeled`` counts the online queries in D_k.

    ``n_queried`` is the number of states asked at this iteration (0 at the last, which is
    evaluated only), ``flags`` the share of the roll-out's states flagged for each of the
    selector's ``flag_reasons`` (they sum to ``query_rate``; empty when nothing was scored),
    ``diagnostics`` what the selector's fit chose (e.g. SHIV's eps and |D_r|),
    ``labelling_s`` a person's seconds on this iteration's queries (0 for the scripted
    supervisor: its compute time is ``timings["supervisor"]``), ``n_skipped`` how many of
    them the person skipped (they are not in D).
    """

    iteration: int
    states_labeled: int
    n_train: int
    cost: float
    train_error: float
    query_rate: float
    wall_time_s: float
    trajectory: Trajectory | None
    timings: dict[str, float]
    n_queried: int = 0
    flags: dict[str, float] = field(default_factory=dict)
    diagnostics: dict[str, float] = field(default_factory=dict)
    labelling_s: float = 0.0
    n_skipped: int = 0


class _Stopwatch:
    """Seconds spent per named phase of an iteration (``with clock("policy_fit"): ...``)."""

    PHASES = ("policy_fit", "rollout", "selector_fit", "selector_score", "supervisor")

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(self.PHASES, 0.0)

    @contextmanager
    def __call__(self, phase: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[phase] += time.perf_counter() - start


class OnlineLearner:
    """Runs ``iterations`` rounds of Step 1 and Step 2 from D0 (paper Sec. V) on a domain.

    The closed loop over :class:`shiv.rounds.LearningRounds`: each round fits the policy on
    D, rolls it out in ``env`` without the supervisor (beta = 0), records its cost, asks the
    supervisor about the states the selector flags, and aggregates them.

    Parameters
    ----------
    env : ShivEnv
        The domain: a Gymnasium environment with ``expert_action()``, ``get_state()``,
        ``set_state()`` and ``episode_cost()`` (:class:`shiv.domains.base.ShivEnv`).
    estimator : scikit-learn estimator
        The policy class, cloned and refitted on D every round (Eq. 6).
    selector : Selector
        Which roll-out states to label (:class:`shiv.selectors.AskAlways` gives DAgger).
    iterations : int
        Online rounds after iteration 0 (the policy of D0 alone); the last is evaluated only.
    horizon : int
        Steps per roll-out.
    seed : int
        The run's seed; roll-out k resets with ``derive_seed(seed, "rollout", k)``.
    stop_cost : float or None
        Stop once a roll-out costs at most this (the paper's grasping rule); None: never.
    progress, description
        A tqdm bar (off when stderr is not a terminal) and its label, also used in the log.
    supervisor : object or None
        Labels the flagged states (default: the scripted :class:`~shiv.supervisor.Supervisor`
        of ``env``; ``supervisor=human`` gives a person's).
    d_dtype : "float64" (default) or "float32"
        Storage precision of the states of D (:class:`shiv.rounds.LearningRounds`); D is
        reserved up front for |D0| + iterations x horizon rows, its largest possible size.
    keep_trajectories : bool, default True
        Whether every result keeps its roll-out; False keeps only the latest one's (earlier
        results get ``trajectory=None``): 20 roll-outs of 5,000 driving states would hold
        1.6 GB of float64 features.
    """

    def __init__(
        self,
        env: ShivEnv,
        estimator: Any,
        selector: Selector,
        *,
        iterations: int,
        horizon: int,
        seed: int,
        stop_cost: float | None = None,
        progress: bool = True,
        description: str = "iterations",
        supervisor: Any = None,
        d_dtype: str = "float64",
        keep_trajectories: bool = True,
    ) -> None:
        self.env = env
        self.estimator = estimator
        self.selector = selector
        self.iterations = iterations
        self.horizon = horizon
        self.seed = seed
        self.stop_cost = stop_cost
        self.progress = progress
        self.description = description
        self.supervisor = supervisor
        self.d_dtype = d_dtype
        self.keep_trajectories = keep_trajectories

    def learn(self, X0: np.ndarray, U0: np.ndarray) -> list[IterationResult]:
        """Learn from the demonstrations (X0, U0); one result per iteration 0..iterations."""
        supervisor = self.supervisor if self.supervisor is not None else Supervisor(self.env)
        rounds = LearningRounds(
            self.estimator,
            self.selector,
            X0,
            U0,
            dtype=self.d_dtype,
            capacity=len(X0) + self.iterations * self.horizon,
        )
        results: list[IterationResult] = []
        bar = tqdm(
            total=self.iterations + 1,
            desc=self.description,
            disable=None if self.progress else True,
            leave=False,
        )
        for k in range(self.iterations + 1):
            start = time.perf_counter()
            clock = _Stopwatch()
            labeled_before = supervisor.queries
            with clock("policy_fit"):
                policy = rounds.fit_policy()
            with clock("rollout"):
                trajectory = rollout(
                    self.env,
                    policy_controller(policy),
                    self.horizon,
                    derive_seed(self.seed, "rollout", k),
                )
            train_error = float(np.mean(surrogate_loss(policy, rounds.X, rounds.U)))
            done = k == self.iterations or (
                self.stop_cost is not None and trajectory.cost <= self.stop_cost
            )
            query_rate = float("nan")
            n_train = len(rounds.X)
            flags: dict[str, float] = {}
            diagnostics: dict[str, float] = {}
            picked = np.empty(0, dtype=int)
            labelling_s, n_skipped = 0.0, 0
            if not done:
                with clock("selector_fit"):
                    rounds.fit_selector()
                with clock("selector_score"):
                    picked = rounds.flag(trajectory.features)
                query_rate = picked.size / len(trajectory)
                flags = {name: float(np.mean(mask)) for name, mask in rounds.reasons_.items()}
                diagnostics = rounds.diagnostics_
                if picked.size:
                    with clock("supervisor"):
                        labels = supervisor.label(
                            [trajectory.snapshots[i] for i in picked],
                            LabelRequest(k, picked, trajectory),
                        )
                    labelling_s = float(supervisor.last_seconds)
                    given = [j for j, label in enumerate(labels) if label is not None]
                    n_skipped = len(labels) - len(given)
                    if given:
                        rounds.aggregate(
                            trajectory.features[picked[given]],
                            stack_controls([labels[j] for j in given]),
                        )
            results.append(
                IterationResult(
                    iteration=k,
                    states_labeled=labeled_before,
                    n_train=n_train,
                    cost=trajectory.cost,
                    train_error=train_error,
                    query_rate=query_rate,
                    wall_time_s=time.perf_counter() - start,
                    trajectory=trajectory,
                    timings=clock.seconds,
                    n_queried=int(picked.size),
                    flags=flags,
                    diagnostics=diagnostics,
                    labelling_s=labelling_s,
                    n_skipped=n_skipped,
                )
            )
            if not self.keep_trajectories and len(results) > 1:
                results[-2].trajectory = None
            bar.set_postfix(cost=f"{trajectory.cost:.3g}", labeled=labeled_before)
            log.info(
                "%s: iteration %d/%d: cost %.4g, %d states labelled so far, %s",
                self.description,
                k,
                self.iterations,
                trajectory.cost,
                labeled_before,
                f"asked about {picked.size} of {len(trajectory)} roll-out states"
                if not done
                else "evaluated only"
                + (" (the stop rule: cost <= stop_cost)" if k < self.iterations else ""),
            )
            bar.update()
            if done:
                break
        bar.close()
        return results
