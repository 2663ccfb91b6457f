"""``run(cfg) -> results``: one experiment, callable from Hydra, tests or other code.

Builds the domain for trial ``seed``, collects D0 from the demonstrator, measures the
supervisor's own cost, runs the online learner and writes ``results.csv`` (one row per
iteration) plus a PNG of cost against states labelled and the domain's roll-out pictures.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, open_dict

from shiv.app.builders import (
    build_env,
    build_oracles,
    build_policy,
    build_selector,
)
from shiv.app.cache import compute_here, shared_work
from shiv.app.config import ConfigError
from shiv.app.results import (
    RESULTS_FILE,
    RUN_PICTURE,
    RunFacts,
    cost_unit,
    iteration_rows,
    parameter_columns,
    plot_run,
    run_summary,
)
from shiv.app.run_identity import (
    CHECKPOINT_PREFIX,
    MANIFEST_FILE,
    config_fingerprint,
    finished_results,
    mark_reused,
    why_unfinished,
    write_manifest,
)
from shiv.app.run_store import adopt_finished, finished_runs
from shiv.atomic import write_csv_atomic
from shiv.domains.base import ShivEnv
from shiv.evaluation import supervisor_evaluation
from shiv.learner import IterationResult, OnlineLearner
from shiv.rounds import reported_reasons
from shiv.supervisor import collect_demonstrations, supervisor_cost

log = logging.getLogger(__name__)


def matched_counts(results_csv: Path) -> list[int]:
    """Queries per online iteration of a finished run, from its ``results.csv``.

    Iteration k asked ``states_labeled[k+1] - states_labeled[k]`` states (the ``n_queried``
    column where present); the last, evaluated-only iteration asks none and is left out.
    """
    frame = pd.read_csv(results_csv).sort_values("iteration")
    if "n_queried" in frame:
        counts = frame["n_queried"].to_numpy()[:-1]
    else:
        counts = np.diff(frame["states_labeled"].to_numpy())
    return [int(c) for c in counts] or [0]


def resolve_matched_counts(cfg: DictConfig) -> DictConfig:
    """``method.match_dir`` turned into ``method.counts`` (the random control,
    docs/configuration.md: as many queries per iteration as the run it matches).

    The run matched is ``<match_dir>/seed<seed>/results.csv``. The counts are written into
    the config before the run's fingerprint is taken, so a changed reference run changes
    the random control's identity too and resume recomputes it.
    """
    match_dir = cfg.method.get("match_dir")
    if not match_dir:
        return cfg
    path = Path(match_dir) / f"seed{int(cfg.seed)}" / RESULTS_FILE
    if (reason := why_unfinished(path.parent)) is not None:
        raise ConfigError(
            f"method.match_dir={match_dir!r} is not allowed: it must hold seed<seed>/"
            f"{RESULTS_FILE} of a finished run to match, and {path.parent} has {reason}"
        )
    cfg = cfg.copy()
    with open_dict(cfg):
        cfg.method.counts = matched_counts(path)
        cfg.method.match_dir = None
    log.info("random control matched to %s: %s queries per iteration", path, cfg.method.counts)
    return cfg


def run(
    cfg: DictConfig, output_dir: str | Path | None = None, *, person: Any = None
) -> pd.DataFrame:
    """Run one experiment described by ``cfg``; return (and save) its per-iteration results.

    Each finished iteration is in ``results.csv`` at once and the learner's checkpoint
    beside it every ``checkpoint_every_s`` seconds, so an interrupted run (Ctrl-C:
    :class:`RunInterrupted`) continues after its last checkpoint (or from the start, if it
    had none) when called again with the same config and directory; the manifest,
    written last, marks it finished. With ``supervisor=human`` (or ``demonstrator=human``) a
    person labels in a window; ``person`` stands in for them (tests:
    :class:`shiv.human.person.ScriptedPerson`).
    """
    out = Path(output_dir if output_dir is not None else cfg.output_dir)
    cfg = resolve_matched_counts(cfg)
    fingerprint = config_fingerprint(cfg)
    if cfg.resume and (done := reuse_finished(cfg, out, fingerprint)) is not None:
        return done
    if cfg.resume and (done := adopt_elsewhere(cfg, out, fingerprint)) is not None:
        return done
    checkpoint = prepare_run_dir(out, fingerprint, keep_checkpoint=bool(cfg.resume))
    cfg, chosen = resolve_bandwidths(cfg, out)
    started = time.perf_counter()
    env = build_env(cfg)
    history, facts = learn_online(cfg, env, out, fingerprint, checkpoint, chosen, person)
    log.info("run finished in %.1f s; results in %s", time.perf_counter() - started, out.resolve())
    results = pd.DataFrame(iteration_rows(cfg, env, history, facts, fingerprint))
    csv_path = write_csv_atomic(results, out / RESULTS_FILE)
    if cfg.pictures:
        draw_best_effort(
            out,
            lambda: env.save_rollout_pictures(visited_states(history[-1].trajectory), out),
            lambda: plot_run(csv_path, out / RUN_PICTURE),
        )
    ended_by = "iterations" if len(history) == int(cfg.iterations) + 1 else "stop_cost"
    write_manifest(out, fingerprint, len(results), ended_by)
    checkpoint.unlink(missing_ok=True)
    record_finished(cfg, out, fingerprint)
    log.info("%s", run_summary(cfg, results, getattr(env, "cost_unit", "cost")))
    env.close()
    return results


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run: ``finished`` iterations are in ``out``'s results.csv, and the
    same config and directory continue after the last checkpoint (or from the start)."""

    def __init__(self, out: Path, finished: int) -> None:
        super().__init__(f"interrupted after {finished} finished iterations in {out}")
        self.out = out
        self.finished = finished


def reuse_finished(cfg: DictConfig, out: Path, fingerprint: str) -> pd.DataFrame | None:
    """The results of a finished run of this config in ``out`` (its picture redrawn if it is
    missing), or None when there is none to reuse."""
    done = finished_results(out, fingerprint)
    if done is None:
        return None
    log.info("%s already holds a finished run of this config; not recomputed", out)
    mark_reused(out, fingerprint)
    record_finished(cfg, out, fingerprint)
    log.info("%s", run_summary(cfg, done, cost_unit(done) or "cost"))
    if cfg.pictures and not (out / RUN_PICTURE).is_file():
        draw_best_effort(out, lambda: plot_run(out / RESULTS_FILE, out / RUN_PICTURE))
    return done


def adopt_elsewhere(cfg: DictConfig, out: Path, fingerprint: str) -> pd.DataFrame | None:
    """The results of a finished run of this config in another directory, adopted into
    ``out`` (:mod:`shiv.app.run_store`: the shared-work directory's index of finished runs),
    or None when the cache is off or no other directory holds one."""
    store = finished_runs(cfg)
    source = store.find(fingerprint, besides=out) if store is not None else None
    if source is None or not adopt_finished(source, out, fingerprint):
        return None
    return reuse_finished(cfg, out, fingerprint)


def record_finished(cfg: DictConfig, out: Path, fingerprint: str) -> None:
    """Name ``out`` in the index of finished runs (when the shared-work cache is on), so
    another directory that needs the same run adopts it (:func:`adopt_elsewhere`)."""
    if (store := finished_runs(cfg)) is not None:
        store.record(fingerprint, out)


def prepare_run_dir(out: Path, fingerprint: str, *, keep_checkpoint: bool) -> Path:
    """Make ``out`` ready for a run that is not finished; return its checkpoint's path.

    A stale manifest goes first (an unfinished run has none, so its partial results.csv is
    never taken for a finished run); so do checkpoints of other configs or code, and this
    config's own unless it may be resumed (``resume=false`` starts from scratch).
    """
    out.mkdir(parents=True, exist_ok=True)
    (out / MANIFEST_FILE).unlink(missing_ok=True)
    checkpoint = out / f"{CHECKPOINT_PREFIX}{fingerprint}.pkl"
    for stale in out.glob(f"{CHECKPOINT_PREFIX}*.pkl"):
        if stale != checkpoint or not keep_checkpoint:
            stale.unlink()
    return checkpoint


def resolve_bandwidths(cfg: DictConfig, out: Path) -> tuple[DictConfig, dict[str, float]]:
    """``method.sigma=auto`` / ``method.sigma_r=auto`` replaced by the tuned values and the
    ``sigma_chosen`` / ``sigma_r_chosen`` columns (:mod:`shiv.app.tune`)."""
    from shiv.app.tune import resolve_auto_bandwidths

    return resolve_auto_bandwidths(cfg, run_dir=out)


def scripted_start(cfg: DictConfig, env: ShivEnv) -> tuple[np.ndarray, np.ndarray, float, float]:
    """What every method of a seed starts from: D0 = (X0, U0) from the scripted
    demonstrator, C_sup over the domain's supervisor episodes, and C_sup over the
    evaluation episodes."""
    seed = int(cfg.seed)
    X0, U0 = collect_demonstrations(env, cfg.demo_episodes, cfg.demo_horizon, seed)
    c_sup = supervisor_cost(env, cfg.domain.supervisor_episodes, cfg.horizon, seed)
    return X0, U0, c_sup, supervisor_eval_cost(cfg, env)


def supervisor_eval_cost(cfg: DictConfig, env: ShivEnv) -> float:
    """C_sup over the run's evaluation episodes (the start states the learner evaluates
    each policy on)."""
    horizon = int(cfg.eval_horizon if cfg.eval_horizon is not None else cfg.horizon)
    evaluation = supervisor_evaluation(env, int(cfg.eval_episodes), horizon, int(cfg.seed))
    return float(evaluation.mean)


class DurableResults:
    """``on_iteration`` of the learner: results.csv rewritten atomically after each
    iteration, so a run stopped at any moment keeps every iteration it finished. They are
    flushed to the disk (``fsync``) only with ``flush``, as when a person labels: a flush
    per iteration is a noticeable share of a scripted run (BENCHMARKS.md, "The checkpoint
    interval"), and after a crash of the machine a scripted run starts afresh anyway (its
    checkpoint is not flushed); the finished run's results.csv always is.

    Resumed, the rows of the iterations finished before come first, from the partial
    results.csv of the same config (the learner does not report them again).
    """

    def __init__(
        self,
        cfg: DictConfig,
        env: ShivEnv,
        out: Path,
        facts: RunFacts,
        fp: str,
        *,
        flush: bool = True,
    ):
        self.cfg, self.env, self.path, self.facts, self.fp = cfg, env, out / RESULTS_FILE, facts, fp
        self.flush = flush
        self.params = parameter_columns(cfg)
        self.history: list[IterationResult] = []
        self.earlier = self._earlier_rows()

    def _earlier_rows(self) -> pd.DataFrame:
        try:
            frame = pd.read_csv(self.path)
        except (OSError, ValueError):
            return pd.DataFrame()
        same = "config_hash" in frame and (frame["config_hash"].astype(str) == self.fp).all()
        return frame if same else pd.DataFrame()

    @property
    def finished(self) -> int:
        """Iterations finished and written, in this session and before it."""
        return len(self.frame())

    def frame(self) -> pd.DataFrame:
        rows = iteration_rows(self.cfg, self.env, self.history, self.facts, self.fp, self.params)
        new = pd.DataFrame(rows)
        if self.earlier.empty or new.empty:
            return new if self.earlier.empty else self.earlier
        earlier = self.earlier[self.earlier["iteration"] < new["iteration"].min()]
        new["time_labelling_cum_s"] += earlier["time_labelling_s"].sum()
        return pd.concat([earlier, new], ignore_index=True)

    def __call__(self, result: IterationResult) -> None:
        self.history.append(result)
        write_csv_atomic(self.frame(), self.path, durable=self.flush)


def learn_online(
    cfg: DictConfig,
    env: ShivEnv,
    out: Path,
    fingerprint: str,
    checkpoint: Path,
    chosen: dict[str, float],
    person: Any = None,
) -> tuple[list[IterationResult], RunFacts]:
    """D0 from the demonstrator, the supervisor's cost, then the online learner's iterations
    (paper Sec. V), each written durably; the oracles are closed however learning ends."""
    seed = int(cfg.seed)
    budget = cfg.method.get("budget")
    shared = shared_work(cfg) or compute_here
    supervisor, demonstrator = build_oracles(cfg, env, out, fingerprint, person)
    try:
        if demonstrator is None:
            X0, U0, c_sup, c_sup_eval = shared("start", lambda: scripted_start(cfg, env))
            demo_s = 0.0
        else:
            X0, U0 = demonstrator.collect(env, cfg.demo_episodes, cfg.demo_horizon, seed)
            demo_s = demonstrator.seconds
            c_sup = supervisor_cost(env, cfg.domain.supervisor_episodes, cfg.horizon, seed)
            c_sup_eval = supervisor_eval_cost(cfg, env)
        selector = build_selector(cfg, env)
        facts = RunFacts(
            d0_size=len(X0),
            supervisor_cost=c_sup,
            demonstration_s=demo_s,
            flag_reasons=reported_reasons(selector, budget),
            budget=float("nan") if budget is None else float(budget),
            supervisor_eval_cost=c_sup_eval,
            chosen=chosen,
        )
        learner = OnlineLearner(
            env,
            build_policy(cfg),
            selector,
            iterations=int(cfg.iterations),
            horizon=int(cfg.horizon),
            seed=seed,
            stop_cost=cfg.domain.stop_cost,
            progress=bool(cfg.progress),
            description=f"{cfg.domain.name}/{cfg.method.name} seed {seed}",
            supervisor=supervisor,
            d_dtype=str(cfg.scale.d_dtype),
            keep_trajectories=bool(cfg.scale.keep_trajectories),
            budget=budget,
            reference_cost=c_sup,
            shared=None if shared is compute_here else shared,
            **evaluation_settings(cfg),
        )
        every_s = checkpoint_interval(cfg)
        durable = DurableResults(cfg, env, out, facts, fingerprint, flush=every_s == 0)
        try:
            history = learner.learn(
                X0, U0, on_iteration=durable, checkpoint=checkpoint, checkpoint_every_s=every_s
            )
        except KeyboardInterrupt:
            raise RunInterrupted(out, durable.finished) from None
    finally:
        supervisor.close()
        if demonstrator is not None:
            demonstrator.close()
    if len(history) == 1 and cfg.domain.stop_cost is not None:
        log.info(
            "the policy trained on D0 already costs %.4g <= stop_cost %s: nothing to learn, "
            "no iteration asked the supervisor",
            history[0].cost,
            cfg.domain.stop_cost,
        )
    return history, facts


def visited_states(trajectory: Any) -> list[Any]:
    """Every state of a roll-out, the final one (after the last control) included."""
    return [*trajectory.snapshots, trajectory.final_snapshot]


def draw_best_effort(out: Path, *draws: Callable[[], object]) -> None:
    """Draw a run's pictures; a failure (disk full, a directory in the way) is one log line,
    never the loss of the results already written."""
    for draw in draws:
        try:
            draw()
        except Exception as err:  # pictures are optional, results are not
            log.warning("%s: a picture could not be written (%s: %s)", out, type(err).__name__, err)


def checkpoint_interval(cfg: DictConfig) -> float:
    """Seconds of learning between checkpoints: ``checkpoint_every_s``, but 0 (after every
    iteration, results.csv flushed too) when a person labels or demonstrates: their time
    is not for running again."""
    person = human_supervisor(cfg) or cfg.get("demonstrator", "scripted") == "human"
    return 0.0 if person else float(cfg.checkpoint_every_s)


def human_supervisor(cfg: DictConfig) -> bool:
    """Whether a person labels (``supervisor=human``): a person is never asked to audit."""
    return (cfg.get("supervisor") or {}).get("name", "scripted") == "human"


def evaluation_settings(cfg: DictConfig) -> dict[str, Any]:
    """The learner's ``audit`` (never for a person), ``eval_episodes``, ``eval_horizon`` and
    ``eval_iterations``."""
    return {
        "audit": bool(cfg.audit) and not human_supervisor(cfg),
        "eval_episodes": int(cfg.eval_episodes),
        "eval_horizon": cfg.eval_horizon,
        "eval_iterations": str(cfg.eval_iterations),
    }
