"""The online learner of paper Sec. V: DAgger when the selector asks always, SHIV otherwise.

Each iteration k fits pi_k on D_k (Step 1, Eq. 6), rolls pi_k out without mixing in the
supervisor (beta = 0, footnote 1), records its cost, asks the supervisor about the states
the selector calls risky and aggregates them into D_{k+1} (Step 2). Iteration 0 is the
policy trained on D0 alone; the roll-out of the last iteration is evaluated, not labelled.
The rounds themselves are :class:`shiv.rounds.LearningRounds`; this module adds the
simulated domain, the scripted supervisor, the bookkeeping and the checkpoint.
"""

from __future__ import annotations

import hashlib
import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import is_classifier, is_regressor
from tqdm.auto import tqdm

from shiv.checkpoint import (
    NO_ATTRIBUTES,
    Mark,
    Progress,
    attributes_of,
    digest,
    identity,
    interrupts_deferred,
    load_checkpoint,
    save_checkpoint,
)
from shiv.domains.base import ShivEnv
from shiv.evaluation import audit, evaluate, evaluation_measures
from shiv.params import InvalidParameterError, check_int, check_real
from shiv.policies.losses import surrogate_loss
from shiv.rollout import Trajectory, policy_controller, rollout
from shiv.rounds import STORAGE_DTYPES, LearningRounds, check_budget, check_budget_labels
from shiv.seeding import derive_seed
from shiv.selectors.base import Selector
from shiv.supervisor import LabelRequest, Supervisor, stack_controls

log = logging.getLogger(__name__)

#: Which iterations the evaluation episodes score: every one, or the first and the last.
EVAL_ITERATIONS = ("all", "ends")

#: What the learner calls on a domain beyond Gymnasium's ``reset`` and ``step``.
ENV_METHODS = ("get_state", "set_state", "expert_action", "episode_cost")


@dataclass
class IterationResult:
    """What one iteration measured; ``states_labeled`` counts the online queries in D_k.

    ``n_queried`` is the number of states asked at this iteration (0 at the last, which is
    evaluated only), ``flags`` the share of the roll-out's states flagged for each of the
    selector's ``flag_reasons`` (they sum to ``query_rate``; empty when nothing was scored),
    ``diagnostics`` what the selector's fit chose (e.g. SHIV's eps and |D_r|),
    ``labelling_s`` a person's seconds on this iteration's queries (0 for the scripted
    supervisor: its compute time is ``timings["supervisor"]``), ``n_skipped`` how many of
    them the person skipped (they are not in D), ``measures`` further per-iteration numbers
    (evaluation episodes, the audit), one column each.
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
    measures: dict[str, float] = field(default_factory=dict)


class _Stopwatch:
    """Seconds spent per named phase of an iteration (``with clock("policy_fit"): ...``)."""

    PHASES = (
        "policy_fit",
        "rollout",
        "selector_fit",
        "selector_score",
        "supervisor",
        "audit",
        "eval",
    )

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
        The policy class, cloned and refitted on D every round (Eq. 6): a classifier for a
        domain with ``control_type == "discrete"``, a regressor for a continuous one.
    selector : Selector
        Which roll-out states to label (:class:`shiv.selectors.AskAlways` gives DAgger).
    iterations : int >= 0
        Online rounds after iteration 0 (the policy of D0 alone); the last is evaluated only.
    horizon : int >= 1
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
    budget : float in (0, 1] or None
        None (default): the selector's own rule decides what to ask. b: every online
        iteration asks the round(b x T) highest-``score`` states of its T-state roll-out,
        ties broken by ``derive_seed(seed, "budget", k)`` (:meth:`LearningRounds.flag`);
        picked states the selector's own rule would not flag count under the flag reason
        ``"budget"`` (:func:`shiv.rounds.reported_reasons`). The selector needs ``score``.
    budget_labels : int >= 1 or None
        Instead of ``budget``: every online iteration asks the ``min(n, T)``
        highest-``score`` states of its T-state roll-out, ties broken as for ``budget``, so
        every selector asks exactly n labels per iteration also where episodes end early
        (at "5 % of each roll-out", roll-outs of different lengths ask different numbers).
        Random at n labels: :class:`shiv.selectors.RandomQuery` (any ``rate``: its score is
        a random order) under ``budget_labels=n``.
    audit : bool, default False
        Also label every state of each labelled iteration's roll-out with the env's scripted
        supervisor, for the record only (never added to D, never counted as a query; its
        time is ``timings["audit"]``), and report how risky the roll-out truly was and what
        each flag reason was worth (:func:`shiv.evaluation.audit`). Only meaningful with a
        scripted supervisor: whoever runs a person as the supervisor passes False.
    eval_episodes : int >= 0, default 0
        After each iteration's policy fit, that many evaluation episodes of pi_k on start
        states of their own (:func:`shiv.evaluation.evaluate`; never used for learning):
        ``measures`` gets ``eval_cost`` (mean cost), ``eval_cost_se`` (its standard error)
        and ``eval_<name>`` for every number the env reports per episode. Their time is
        ``timings["eval"]``. 0: none (the learning roll-out's ``cost`` only).
    eval_horizon : int >= 1 or None
        Steps per evaluation episode (None: ``horizon``).
    eval_iterations : "all" (default) or "ends"
        Which iterations' policies the evaluation episodes score: every one, or only
        iteration 0 (the D0 policy: C_base) and the last (where learning ends: the
        ``iterations``-th, or the one the stop rule ends at), for a measurement that reads
        only those (paper Table I: the final performance). The others' ``measures`` lack
        the ``eval_*`` numbers (NaN in results.csv); nothing else changes, since no
        evaluation feeds the learning.
    reference_cost : float or None
        The supervisor's cost (C_sup), shown beside the policy's in the log line, with the
        env's ``cost_unit`` (e.g. ``iteration 2/6: cost 3 crashes (supervisor 1.2), ...``).
    shared : callable or None
        ``shared(part, compute) -> value``: where iteration 0's method-independent work
        comes from (its roll-out, its evaluation episodes and the audit's labels: iteration
        0 is the policy of D0 alone, the same for every selector), e.g. a
        :class:`shiv.app.cache.SharedWork` that returns the value another run of the same
        seed stored. None (default): computed here. It must return what ``compute()``
        would: the policy of D0 is refitted either way and the results do not change.

    Attributes
    ----------
    policy_ : the policy of the last iteration (fitted on the final D).
    X_, U_ : the states and controls of the final D (read-only arrays).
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
        budget: float | None = None,
        budget_labels: int | None = None,
        audit: bool = False,
        eval_episodes: int = 0,
        eval_horizon: int | None = None,
        eval_iterations: str = "all",
        reference_cost: float | None = None,
        shared: Callable[[str, Callable[[], Any]], Any] | None = None,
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
        self.budget = budget
        self.budget_labels = budget_labels
        self.audit = audit
        self.eval_episodes = eval_episodes
        self.eval_horizon = eval_horizon
        self.eval_iterations = eval_iterations
        self.reference_cost = reference_cost
        self.shared = shared

    #: True once an interrupt came inside a fit where it could not be held until its end.
    _unsafe_to_checkpoint = False
    #: The selector's attributes before the fit of the iteration under way (None between).
    _selector_before_fit: dict[str, Any] | None = None

    def learn(
        self,
        X0: np.ndarray,
        U0: np.ndarray,
        *,
        on_iteration: Callable[[IterationResult], None] | None = None,
        checkpoint: str | Path | None = None,
        checkpoint_every_s: float = 0.0,
    ) -> list[IterationResult]:
        """Learn from the demonstrations (X0, U0); one result per iteration 0..iterations.

        ``on_iteration(result)`` is called as soon as each iteration computed by this call
        is complete (after the checkpoint, if any, is written), e.g. to save it durably.
        ``checkpoint`` is a file: after an iteration what is needed to continue (D, the
        fitted selector, the results so far, the supervisor's query count) is pickled there
        atomically; if it exists when ``learn`` starts, learning continues after its last
        iteration, with results equal to an uninterrupted run's, and the earlier results
        are returned first (``on_iteration`` is not called again for them). A checkpoint
        written by other settings or another D0 is refused; it is a pickle, so load only
        your own. ``checkpoint_every_s``: the checkpoint is written after the first
        iteration that ends at least this many seconds after the last one was written (or
        learning started); 0 writes it after every iteration. An interval keeps the
        checkpoint's cost a small share of a run (measured by
        ``benchmarks/bench_checkpoint_interval.py``, BENCHMARKS.md), and a run stopped before
        its first checkpoint simply runs again.
        """
        check_real(checkpoint_every_s, "checkpoint_every_s", low=0.0, closed="left")
        self._check_settings()
        self._unsafe_to_checkpoint, self._selector_before_fit = False, None
        supervisor = self.supervisor if self.supervisor is not None else Supervisor(self.env)
        fingerprint = self._fingerprint(X0, U0)
        progress = load_checkpoint(checkpoint, fingerprint) if checkpoint is not None else None
        if progress is None:
            progress = Progress(fingerprint, self._new_rounds(X0, U0), [], supervisor.queries)
        else:
            supervisor.queries = progress.queries
            log.info(
                "%s: resuming from %s after iteration %d",
                self.description,
                checkpoint,
                progress.results[-1].iteration,
            )
        bar = tqdm(
            total=self.iterations + 1,
            initial=len(progress.results),
            desc=self.description,
            disable=None if self.progress else True,
            leave=False,
        )
        saved_at = time.perf_counter()
        saved = len(progress.results)  # the iterations the checkpoint on disk holds
        reported = Mark(len(progress.results), len(progress.rounds.X), supervisor.queries)
        try:
            while not progress.finished:
                k = len(progress.results)
                result, finished = self._iteration(k, progress.rounds, supervisor)
                with interrupts_deferred(self):
                    progress.results.append(result)
                    progress.finished = finished
                    if not self.keep_trajectories and k > 0:
                        progress.results[-2].trajectory = None
                    progress.queries = supervisor.queries
                due = time.perf_counter() - saved_at >= checkpoint_every_s
                if checkpoint is not None and due:
                    save_checkpoint(checkpoint, progress)
                    saved, saved_at = len(progress.results), time.perf_counter()
                if on_iteration is not None:
                    on_iteration(result)
                with interrupts_deferred(self):
                    reported = Mark(len(progress.results), len(progress.rounds.X), progress.queries)
                    self._selector_before_fit = None
                bar.set_postfix(cost=f"{result.cost:.3g}", labeled=result.states_labeled)
                bar.update()
        except KeyboardInterrupt:
            bar.close()
            if checkpoint is not None and reported.results > saved:
                self._checkpoint_interrupted(checkpoint, progress, reported)
            raise
        bar.close()
        self.policy_ = progress.rounds.policy_
        self.X_ = progress.rounds.X
        self.U_ = progress.rounds.U
        return list(progress.results)

    def _checkpoint_interrupted(self, path: str | Path, progress: Progress, mark: Mark) -> None:
        """Ctrl-C: write the checkpoint of the iterations finished and reported, so that the
        same call continues after them whatever the interval.

        The iteration under way is dropped: D goes back to its size after the last reported
        iteration (rows are only ever appended to it) and the supervisor's count with it;
        the selector gets back the attributes it had before this iteration's fit (a fit
        counts, e.g. :class:`~shiv.selectors.RandomQuery`'s iteration; the shared kernel
        engine it refers to may hold this iteration's D, which the next fit of the same D
        reuses as it is); the policy is refitted first thing anyway. A fit is never left
        half-done (an interrupt during one waits for its end). If the interrupt came where
        it could not wait (a SIGINT handler other than Python's own), or the selector keeps
        no attributes to restore, nothing is written: the last checkpoint stands.
        """
        if self._unsafe_to_checkpoint or self._selector_before_fit is NO_ATTRIBUTES:
            log.warning(
                "%s: interrupted where the state could not be kept whole; the checkpoint on "
                "disk (if any) stands",
                self.description,
            )
            return
        del progress.results[mark.results :]
        progress.rounds.rewind(mark.rows)
        if self._selector_before_fit is not None:  # the selector as the last iteration left it
            vars(progress.rounds.selector).clear()
            vars(progress.rounds.selector).update(self._selector_before_fit)
        progress.queries = mark.queries
        progress.finished = False
        save_checkpoint(path, progress)
        log.info(
            "%s: interrupted; %d finished iterations checkpointed to %s",
            self.description,
            mark.results,
            path,
        )

    def _new_rounds(self, X0: np.ndarray, U0: np.ndarray) -> LearningRounds:
        return LearningRounds(
            self.estimator,
            self.selector,
            X0,
            U0,
            dtype=self.d_dtype,
            capacity=len(X0) + self.iterations * self.horizon,
        )

    def _iteration(
        self, k: int, rounds: LearningRounds, supervisor: Any
    ) -> tuple[IterationResult, bool]:
        """Iteration k: Step 1, the roll-out, and Step 2 unless learning ends here."""
        start = time.perf_counter()
        clock = _Stopwatch()
        with clock("policy_fit"), interrupts_deferred(self):
            policy = rounds.fit_policy()
        with clock("rollout"):
            # One controller per fitted policy: the roll-out's and the evaluation episodes'.
            controller = policy_controller(policy)
            trajectory = self._once(
                k,
                "iteration0_rollout",
                lambda: rollout(
                    self.env,
                    controller,
                    self.horizon,
                    derive_seed(self.seed, "rollout", k),
                ),
            )
        done = k == self.iterations or (
            self.stop_cost is not None and trajectory.cost <= self.stop_cost
        )
        measures: dict[str, float] = {}
        if self.eval_episodes and (self.eval_iterations == "all" or k == 0 or done):
            with clock("eval"):
                evaluation = self._once(
                    k,
                    "iteration0_eval",
                    lambda: evaluate(
                        self.env,
                        controller,
                        self.eval_episodes,
                        self.eval_horizon or self.horizon,
                        self.seed,
                    ),
                )
            measures.update(evaluation_measures(evaluation))
        train_loss = surrogate_loss(policy, rounds.X, rounds.U)
        result = IterationResult(
            iteration=k,
            states_labeled=supervisor.queries,
            n_train=len(rounds.X),
            cost=trajectory.cost,
            train_error=float(np.mean(train_loss)),
            query_rate=float("nan"),
            wall_time_s=0.0,
            trajectory=trajectory,
            timings=clock.seconds,
            measures=measures,
        )
        if not done:
            picked = self._ask(result, rounds, supervisor, clock)
            if self.audit:
                with clock("audit"):
                    labels = self._once(
                        k,
                        "iteration0_audit_labels",
                        lambda: Supervisor(self.env).label(trajectory.snapshots),
                    )
                    result.measures.update(
                        audit(
                            self.env,
                            policy,
                            trajectory,
                            train_loss,
                            picked,
                            rounds.reasons_,
                            labels=labels,
                        )
                    )
        result.wall_time_s = time.perf_counter() - start
        self._log(result, done)
        return result, done

    def _once(self, k: int, part: str, compute: Callable[[], Any]) -> Any:
        """``compute()``, or at iteration 0 (the policy of D0, the same for every selector)
        the value ``shared`` holds for ``part``."""
        if k != 0 or self.shared is None:
            return compute()
        return self.shared(part, compute)

    def _ask(
        self, result: IterationResult, rounds: LearningRounds, supervisor: Any, clock: _Stopwatch
    ) -> np.ndarray:
        """Step 2: fit the selector, label the states it flags and aggregate them into D;
        returns the roll-out steps asked."""
        trajectory = result.trajectory
        with clock("selector_fit"), interrupts_deferred(self):
            self._selector_before_fit = attributes_of(rounds.selector)
            rounds.fit_selector()
        with clock("selector_score"), interrupts_deferred(self):
            picked = rounds.flag(
                trajectory.features,
                self.budget,
                derive_seed(self.seed, "budget", result.iteration),
                budget_labels=self.budget_labels,
            )
        result.query_rate = picked.size / len(trajectory)
        result.n_queried = int(picked.size)
        result.flags = {name: float(np.mean(mask)) for name, mask in rounds.reasons_.items()}
        result.diagnostics = rounds.diagnostics_
        if not picked.size:
            return picked
        with clock("supervisor"):
            labels = supervisor.label(
                [trajectory.snapshots[i] for i in picked],
                LabelRequest(result.iteration, picked, trajectory),
            )
        result.labelling_s = float(supervisor.last_seconds)
        given = [j for j, label in enumerate(labels) if label is not None]
        result.n_skipped = len(labels) - len(given)
        if given:
            rounds.aggregate(
                trajectory.features[picked[given]], stack_controls([labels[j] for j in given])
            )
        return picked

    def _log(self, result: IterationResult, done: bool) -> None:
        """One line per iteration: the costs with their unit beside the supervisor's."""
        if not done:
            what = f"asked about {result.n_queried} of {len(result.trajectory)} roll-out states"
        else:
            what = "evaluated only" + (
                " (the stop rule: cost <= stop_cost)" if result.iteration < self.iterations else ""
            )
        log.info(
            "%s: iteration %d/%d: %s, %d states labelled so far, %s",
            self.description,
            result.iteration,
            self.iterations,
            describe_cost(result, getattr(self.env, "cost_unit", "cost"), self.reference_cost),
            result.states_labeled,
            what,
        )

    def _fingerprint(self, X0: np.ndarray, U0: np.ndarray) -> str:
        """What a checkpoint must match: every setting that changes results, and D0."""
        settings = (
            self.iterations,
            self.horizon,
            self.seed,
            self.stop_cost,
            str(self.d_dtype),
            self.budget,
            bool(self.audit),
            self.eval_episodes,
            self.eval_horizon,
            self.eval_iterations,
            identity(self.estimator),
            identity(self.selector),
            type(self.env).__qualname__,
        )
        if self.budget_labels is not None:  # only when set, so older checkpoints still match
            settings += (("budget_labels", self.budget_labels),)
        text = repr(settings) + digest(np.asarray(X0)) + digest(np.asarray(U0))
        return hashlib.sha256(text.encode()).hexdigest()

    def _check_settings(self) -> None:
        """Refuse, with one line, settings that would fail late or run silently wrong."""
        check_int(self.iterations, "iterations", low=0)
        check_int(self.horizon, "horizon", low=1)
        if self.stop_cost is not None:
            check_real(self.stop_cost, "stop_cost", low=-np.inf)
        if str(self.d_dtype) not in STORAGE_DTYPES:
            raise InvalidParameterError("d_dtype", self.d_dtype, f"one of {STORAGE_DTYPES}")
        if not isinstance(self.audit, bool | np.bool_):
            raise InvalidParameterError("audit", self.audit, "True or False")
        check_int(self.eval_episodes, "eval_episodes", low=0)
        if self.eval_horizon is not None:
            check_int(self.eval_horizon, "eval_horizon", low=1)
        if self.eval_iterations not in EVAL_ITERATIONS:
            raise InvalidParameterError(
                "eval_iterations", self.eval_iterations, f"one of {EVAL_ITERATIONS}"
            )
        check_env(self.env)
        check_selector(self.selector)
        check_budget(self.budget, self.selector)
        check_budget_labels(self.budget_labels, self.selector, self.budget)
        check_policy_fits_controls(self.estimator, self.env)


def describe_cost(result: IterationResult, unit: str, reference: float | None = None) -> str:
    """``cost 3 crashes (supervisor 1.2)``, plus the evaluation episodes' mean and standard
    error when there are any; a unit of plain ``"cost"`` is not repeated."""
    suffix = "" if unit == "cost" else f" {unit}"
    text = f"cost {result.cost:.4g}{suffix}"
    if reference is not None:
        text += f" (supervisor {reference:.4g})"
    if "eval_cost" in result.measures:
        se = result.measures.get("eval_cost_se", float("nan"))
        spread = f" +- {se:.2g}" if np.isfinite(se) else ""
        text += f", evaluation {result.measures['eval_cost']:.4g}{spread}{suffix}"
    return text


def check_env(env: Any) -> None:
    """One line naming the :class:`ShivEnv` methods ``env`` lacks (e.g. a plain Gymnasium env)."""
    missing = [
        name for name in ("reset", "step", *ENV_METHODS) if not callable(getattr(env, name, None))
    ]
    if not missing:
        return
    inner = getattr(env, "unwrapped", env)
    hint = (
        "; it wraps a ShivEnv: pass env.unwrapped"
        if inner is not env and all(callable(getattr(inner, name, None)) for name in missing)
        else ": subclass shiv.ShivEnv and implement them"
    )
    raise TypeError(
        f"env {type(env).__name__} lacks the ShivEnv methods {', '.join(missing)} the "
        f"learner needs{hint}"
    )


def check_selector(selector: Any) -> None:
    """One line if ``selector`` lacks ``fit`` or ``is_risky`` (the :class:`Selector` protocol)."""
    missing = [name for name in ("fit", "is_risky") if not callable(getattr(selector, name, None))]
    if missing:
        raise TypeError(
            f"selector {type(selector).__name__} lacks {', '.join(missing)}: a selector has "
            "fit(X, U, policy) -> self and is_risky(X) -> bool array"
        )


def check_policy_fits_controls(estimator: Any, env: Any) -> None:
    """Refuse a regressor on a discrete-control domain and a classifier on a continuous one."""
    control_type = getattr(env, "control_type", None)
    name, domain = type(estimator).__name__, type(env).__name__
    if control_type == "discrete" and is_regressor(estimator):
        raise ValueError(
            f"estimator {name} is a regressor but {domain} has discrete controls "
            "(control_type='discrete'): use a classifier (e.g. sklearn.svm.LinearSVC)"
        )
    if control_type == "continuous" and is_classifier(estimator):
        raise ValueError(
            f"estimator {name} is a classifier but {domain} has continuous controls "
            "(control_type='continuous'): use a regressor (e.g. sklearn.kernel_ridge.KernelRidge)"
        )
