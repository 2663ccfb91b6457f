"""The online learner of paper Sec. V: DAgger when the selector asks always, SHIV otherwise.

Each iteration k fits pi_k on D_k (Step 1, Eq. 6), rolls pi_k out without mixing in the
supervisor (beta = 0, footnote 1), records its cost, asks the supervisor about the states
the selector calls risky and aggregates them into D_{k+1} (Step 2). Iteration 0 is the
policy trained on D0 alone; the roll-out of the last iteration is evaluated, not labelled.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from shiv.domains.base import ShivEnv
from shiv.policies import fit_policy
from shiv.rollout import Trajectory, policy_controller, rollout
from shiv.seeding import derive_seed
from shiv.selectors.losses import surrogate_loss
from shiv.supervisor import Supervisor, stack_controls


@dataclass
class IterationResult:
    """What one iteration measured; ``states_labeled`` counts the online queries in D_k."""

    iteration: int
    states_labeled: int
    n_train: int
    cost: float
    train_error: float
    query_rate: float
    wall_time_s: float
    trajectory: Trajectory


class OnlineLearner:
    """Runs ``iterations`` rounds of Step 1 and Step 2 from D0 (paper Sec. V)."""

    def __init__(
        self,
        env: ShivEnv,
        estimator: Any,
        selector: Any,
        *,
        iterations: int,
        horizon: int,
        seed: int,
        stop_cost: float | None = None,
        progress: bool = True,
        description: str = "iterations",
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

    def learn(self, X0: np.ndarray, U0: np.ndarray) -> list[IterationResult]:
        """Learn from the demonstrations (X0, U0); one result per iteration 0..iterations."""
        supervisor = Supervisor(self.env)
        X, U = np.asarray(X0, dtype=np.float64), np.asarray(U0)
        results: list[IterationResult] = []
        bar = tqdm(
            total=self.iterations + 1,
            desc=self.description,
            disable=None if self.progress else True,
            leave=False,
        )
        for k in range(self.iterations + 1):
            start = time.perf_counter()
            labeled_before = supervisor.queries
            policy = fit_policy(self.estimator, X, U)
            trajectory = rollout(
                self.env,
                policy_controller(policy),
                self.horizon,
                derive_seed(self.seed, "rollout", k),
            )
            train_error = float(np.mean(surrogate_loss(policy, X, U)))
            done = k == self.iterations or (
                self.stop_cost is not None and trajectory.cost <= self.stop_cost
            )
            query_rate = float("nan")
            n_train = len(X)
            if not done:
                self.selector.fit(X, U, policy)
                risky = np.asarray(self.selector.is_risky(trajectory.features), dtype=bool)
                query_rate = float(risky.mean())
                picked = np.flatnonzero(risky)
                if picked.size:
                    labels = supervisor.label([trajectory.snapshots[i] for i in picked])
                    X = np.vstack([X, trajectory.features[picked]])
                    U = np.concatenate([U, stack_controls(labels).reshape(-1, *U.shape[1:])])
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
                )
            )
            bar.set_postfix(cost=f"{trajectory.cost:.3g}", labeled=labeled_before)
            bar.update()
            if done:
                break
        bar.close()
        return results
