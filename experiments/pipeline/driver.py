"""The reproduction's driver: one queue of every run of a scope, then the report.

``python -m shiv.experiments.reproduce`` (its command line: :func:`main`; ``make
reproduce-paper`` and ``make reproduce-study`` call it) plans the scope's stages
(:mod:`shiv.experiments.pipeline.plan`), turns them into one graph of jobs
(:mod:`shiv.experiments.pipeline.jobs`) and settles it on an executor
(:mod:`shiv.experiments.pipeline.executors`: a local pool of ``--jobs`` worker processes, or
Ray tasks) with no barrier between stages. Each artifact is aggregated as soon as its own
jobs are done; at the end come ``ablations.csv``, ``summary.csv``, ``REPORT.md`` and the time
table (:mod:`shiv.experiments.pipeline.timing`).

Two scopes write into the same ``--out``: ``paper`` (the paper's artifacts) and ``study``
(those, the equal-budget learning curves and every ablation with its random control); a
study after a paper-scope reproduction reuses every run that one finished.

Resuming: every job writes to a fixed directory, and a job whose directory holds the
finished run of its very fingerprint is taken as it is, at the cost of composing its config
(:mod:`shiv.experiments.pipeline.run_queue`). Results are written atomically as a run's last
step and aggregation reads nothing else, so a killed reproduction leaves only finished runs
(and checkpoints) behind, and the same command computes just the missing ones and writes
the same artifacts. Its workers die with it, however it dies. One reproduction writes an
output directory at a time (:class:`OutputLock`).

Anything after the options is an override for every run (e.g. ``domain.eval_episodes=1``).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import pandas as pd
from filelock import FileLock, Timeout

from shiv.app.memory import prefer_small_pages
from shiv.experiments.artifacts import aggregate
from shiv.experiments.pipeline.executors import LAUNCHERS, executor
from shiv.experiments.pipeline.jobs import GRID, Graph, Job, build_graph
from shiv.experiments.pipeline.plan import SCALES, SweepPlan, plan_all
from shiv.experiments.pipeline.progress import Progress
from shiv.experiments.pipeline.records import JobRecord, Records, logged_run_seconds
from shiv.experiments.pipeline.run_queue import Preparer, RunQueue, Settled
from shiv.experiments.pipeline.timing import format_timing, timing_table, write_timing
from shiv.experiments.registry import NAMES, SCOPES
from shiv.experiments.report.ablations import ablation_table, write_ablation_table
from shiv.experiments.report.document import write_report
from shiv.experiments.report.summary import build_summary, write_summary

#: Worker processes of the local pool by default: one per core of a 2-core machine.
DEFAULT_WORKERS = 2


def write_outputs(
    out: Path,
    done: Mapping[str, Path],
    scale: str,
    ablation_dirs: Mapping[str, Path] | None = None,
    failed: list[str] | None = None,
) -> None:
    """``ablations.csv``, ``summary.csv`` and ``REPORT.md`` from the artifacts aggregated in
    ``out`` (``done``: artifact -> its sweep directory).

    The artifacts of a sweep that failed are left as an earlier reproduction wrote them, its
    rows of an existing ``summary.csv`` are kept (not replaced by "n/a"), and the report
    lists what this reproduction did not re-run.
    """
    ablations = ablation_table(done, ablation_dirs or {})
    write_ablation_table(ablations, out / "ablations.csv")
    summary = build_summary(out, done, scale)
    missing = sorted({name.split("+")[0] for name in failed or []} & set(NAMES) - set(done))
    previous_path = out / "summary.csv"
    if missing and previous_path.is_file():
        previous = pd.read_csv(previous_path)
        kept = previous[previous["artifact"].isin(missing)]
        summary = pd.concat(
            [summary[~summary["artifact"].isin(kept["artifact"].unique())], kept],
            ignore_index=True,
        )
    write_summary(summary, out / "summary.csv")
    write_report(out, summary, done, scale, ablations, not_rerun=list(failed or []))


class OutputLock:
    """One reproduction per output directory (``filelock``: released by the OS if the holder
    dies, even by ``kill -9``), with a note of who holds it since when."""

    def __init__(self, out: Path) -> None:
        self.lock = FileLock(out / ".reproduce.lock")
        self.owner = out / ".reproduce.owner"

    def acquire(self) -> str | None:
        """None once held; otherwise who holds it (pid, since when, command)."""
        try:
            self.lock.acquire(timeout=0)
        except Timeout:
            try:
                return self.owner.read_text().strip()
            except OSError:
                return "a process that has not yet said who it is"
        self.owner.write_text(
            f"pid {os.getpid()} since {time.strftime('%Y-%m-%d %H:%M:%S')}: {' '.join(sys.argv)}\n"
        )
        return None

    def release(self) -> None:
        self.owner.unlink(missing_ok=True)
        self.lock.release()


#: The shared-work cache of a reproduction, below its output directory.
CACHE_DIR = "cache"


def cache_override(out: Path) -> str:
    """The ``shiv-run`` override that points every run at ``<out>/cache`` (absolute, so the
    launchers' workers find it wherever they start)."""
    return f"cache_dir='{(out / CACHE_DIR).resolve()}'"


def print_timing(out: Path) -> None:
    """The time table of the runs (:mod:`shiv.experiments.pipeline.timing`), written to
    ``<out>/timing.csv`` and printed; a failure to build it is one line, never the loss
    of the artifacts."""
    try:
        table = timing_table(out)
        write_timing(table, out)
    except (OSError, ValueError, KeyError) as err:
        print(f"reproduce: no time table ({type(err).__name__}: {err})", file=sys.stderr)
        return
    print(f"reproduce: time per artifact and stage\n{format_timing(table)}", file=sys.stderr)


def grid_points_of(plans: list[SweepPlan], preparer: Preparer) -> dict[str, list]:
    """Per job that tunes its bandwidths (``method.sigma=auto``), its search's grid points."""
    from omegaconf import open_dict

    from shiv.app.tune import grid_points
    from shiv.experiments.pipeline.jobs import job_id

    points: dict[str, list] = {}
    for plan in plans:
        if plan.artifact != "sigma_procedure":
            continue
        for params in plan.jobs:
            probe = Job(
                "probe",
                plan.name,
                plan.artifact,
                plan.kind,
                str(plan.sweep_dir),
                tuple(plan.overrides),
                dict(params),
            )
            cfg = preparer.compose(probe)
            with open_dict(cfg):
                del cfg["hydra"]
            if cfg.tune.cache_dir is not None:
                points[job_id(plan, params)] = grid_points(cfg)
    return points


class Aggregator:
    """Aggregates each artifact as soon as every job of its own sweep (and random control)
    is done, and keeps what the report needs: the artifacts done, the ablations' directories,
    the stages that failed. A confirmation's jobs are compared later, by the claims."""

    def __init__(self, plans: list[SweepPlan], graph: Graph, out: Path, say: object) -> None:
        self.out, self.say = out, say
        self.sweep_dirs = {p.artifact: p.sweep_dir for p in plans if p.kind == "main"}
        self.ablation_sweeps = {p.ablation: p.sweep_dir for p in plans if p.kind == "ablation"}
        self.members: dict[str, set[str]] = {}
        for job in graph.jobs:
            self.members.setdefault(job.group or job.artifact, set()).add(job.id)
        self.settled: dict[str, str] = {}
        self.done: dict[str, Path] = {}
        self.ablation_dirs: dict[str, Path] = {}
        self.failed: list[str] = []

    def settle(self, settled: Settled) -> None:
        job = settled.job
        self.settled[job.id] = settled.status
        if settled.status in ("failed", "skipped") and job.stage not in self.failed:
            self.failed.append(job.stage)
        key = job.group or job.artifact
        members = self.members[key]
        if key.startswith("confirmation:") or not all(m in self.settled for m in members):
            return
        if any(self.settled[m] not in ("done", "reused") for m in members):
            self.say(f"reproduce: {key} not aggregated: some of its runs did not finish")
            return
        if job.ablation:
            self.ablation_dirs[job.ablation] = self.ablation_sweeps[job.ablation]
            return
        aggregate(job.artifact, self.sweep_dirs[job.artifact], self.out)
        self.done[job.artifact] = self.sweep_dirs[job.artifact]
        self.say(f"reproduce: {job.artifact} aggregated ({len(members)} jobs)")


def reproduce(
    scale: str = "paper",
    out: str | Path = "outputs/paper",
    scope: str = "study",
    launcher: str = "pool",
    workers: int = DEFAULT_WORKERS,
    seeds: int | None = None,
    only: list[str] | None = None,
    extra: list[str] | None = None,
    progress: bool | None = None,
    ablations: bool | None = None,
    cache: bool = True,
    pictures: bool = False,
    confirm: bool | None = None,
) -> int:
    """Run a scope's jobs, aggregate and report. Returns 0, 1 if a job failed, 3 if another
    reproduction holds ``out``, 130 when interrupted.

    ``only``: a subset of the scope's artifacts. ``ablations``: run the ablations of the
    artifacts run (default: every one in the ``study`` scope, in the ``paper`` scope those its
    Findings read). ``cache``: every run reuses the
    work the methods of a seed share from ``<out>/cache`` (:mod:`shiv.app.cache`; the
    results are the same without it). ``pictures``: each run draws its own pictures too
    (``pictures=true``; nothing of the reproduction reads them, and at quick scale they took
    more of a run's time than the run: off by default). ``confirm``: after the study, check
    its claims on fresh seeds (:mod:`shiv.experiments.pipeline.confirmation`; default: in the
    whole ``study`` scope).
    """
    if scale not in SCALES:
        raise ValueError(f"scale={scale!r} is not allowed: one of {SCALES}")
    if scope not in SCOPES:
        raise ValueError(f"scope={scope!r} is not allowed: one of {tuple(SCOPES)}")
    if launcher not in LAUNCHERS:
        raise ValueError(f"launcher={launcher!r} is not allowed: one of {LAUNCHERS}")
    if workers < 1:
        raise ValueError(f"jobs={workers} is not allowed: at least one worker")
    names = list(only) if only else list(SCOPES[scope])
    unknown = sorted(set(names) - set(NAMES))
    if unknown:
        raise ValueError(f"unknown sweeps {unknown}: choose from {list(NAMES)}")
    out = Path(out)
    root = out / "sweeps"
    extra = [
        *([cache_override(out)] if cache else []),
        *([] if pictures else ["pictures=false"]),
        *(extra or []),
    ]
    with_ablations: bool | str = (
        (True if scope == "study" else "paper") if ablations is None else ablations
    )
    plans = plan_all(names, scale, root, seeds, extra, with_ablations)
    total = sum(p.n_runs for p in plans)
    print(
        f"reproduce: {scope} scope, {total} runs of {len(plans)} sweeps at scale={scale} on "
        f"{'a local pool of ' + str(workers) + ' workers' if launcher == 'pool' else 'Ray'}; "
        f"runs in {root}, logs in {out / 'logs'}",
        file=sys.stderr,
    )
    out.mkdir(parents=True, exist_ok=True)
    lock = OutputLock(out)
    if (holder := lock.acquire()) is not None:
        print(
            f"reproduce: {out} is being written by another reproduction ({holder}); wait for "
            "it to finish, or choose another --out",
            file=sys.stderr,
        )
        return 3
    try:
        confirmed = scope == "study" and only is None if confirm is None else confirm
        return _reproduce_locked(plans, out, scale, scope, launcher, workers, progress, confirmed)
    finally:
        lock.release()


def _raise_on_sigterm(signum: int, _frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _reproduce_locked(
    plans: list[SweepPlan],
    out: Path,
    scale: str,
    scope: str,
    launcher: str,
    workers: int,
    progress: bool | None,
    confirm: bool = False,
) -> int:
    from hydra import initialize_config_module

    from shiv.app.config import register_configs

    started = time.perf_counter()
    records = Records(out / "logs")
    records.logs.mkdir(parents=True, exist_ok=True)
    records.open_attempt(time.time(), scope, scale, workers)
    previous = signal.signal(signal.SIGTERM, _raise_on_sigterm)
    register_configs()
    pool = None
    statuses: dict[str, str] = {}
    try:
        with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
            preparer = Preparer()

            def settle_all(stages: list[SweepPlan], what: str) -> Aggregator:
                nonlocal pool
                graph = build_graph(stages, grid_points_of(stages, preparer))
                with Progress(
                    len(graph.jobs),
                    description=f"reproduce ({what}, {scale})",
                    disable=None if progress is None else not progress,
                ) as bar:
                    aggregator = Aggregator(stages, graph, out, bar.write)
                    running: dict[str, str] = {}

                    def settled(s: Settled) -> None:
                        _record(records, s)
                        running.pop(s.job.id, None)
                        if s.status == "failed":
                            lines = str(s.outcome.get("error", "")).strip().splitlines()
                            bar.write(f"reproduce: {s.job.id} FAILED: {lines[0] if lines else ''}")
                        bar.settle(s.status == "done", list(running.values()))
                        aggregator.settle(s)

                    if pool is None:
                        pool = executor(launcher, workers)
                    queue = RunQueue(
                        graph,
                        _Tracking(pool, running, graph),
                        settled,
                        preparer,
                        on_tick=lambda: (records.heartbeat(), bar.tick()),
                    )
                    statuses.update(queue.run())
                return aggregator

            aggregator = settle_all(plans, scope)
            if aggregator.done:
                write_outputs(
                    out, aggregator.done, scale, aggregator.ablation_dirs, aggregator.failed
                )
            if confirm and aggregator.done:
                _confirm(out, scale, plans, settle_all)
                write_outputs(
                    out, aggregator.done, scale, aggregator.ablation_dirs, aggregator.failed
                )
    except KeyboardInterrupt:
        if pool is not None:
            pool.close(kill=True)
            pool = None
        records.close_attempt(time.perf_counter() - started, 130)
        print(
            "reproduce: interrupted; finished runs are kept, run the same command to resume",
            file=sys.stderr,
        )
        return 130
    finally:
        if pool is not None:
            pool.close()
        signal.signal(signal.SIGTERM, previous)
    failed = aggregator.failed
    if not aggregator.done:
        print(f"reproduce: no sweep completed; {out} is left as it was", file=sys.stderr)
    code = 1 if any(s in ("failed", "skipped") for s in statuses.values()) else 0
    records.close_attempt(time.perf_counter() - started, code)
    if aggregator.done:
        print_timing(out)
        print(
            f"reproduce: artifacts, summary.csv and REPORT.md in {out} "
            f"({time.perf_counter() - started:.0f} s in all)",
            file=sys.stderr,
        )
    for name in failed:
        print(
            f"reproduce: stage {name} did not finish; see {out / 'logs' / 'jobs.csv'}",
            file=sys.stderr,
        )
    return code


def _confirm(out: Path, scale: str, plans: list[SweepPlan], settle_all: object) -> None:
    """The confirmation on fresh seeds of the claims the study's report made
    (:mod:`shiv.experiments.pipeline.confirmation`): their runs as one more queue, their
    fresh comparisons written to ``confirmation.csv``, which the report then reads."""
    from shiv.experiments.pipeline.confirmation import (
        confirmation_frames,
        confirmation_stages,
        fresh_seeds,
    )
    from shiv.experiments.report.claims import (
        CONFIRMATION_SEEDS,
        confirmation_plan,
        confirmation_results,
        read_claims,
        write_confirmation,
    )

    claims = read_claims(out)
    plan = confirmation_plan(
        claims, CONFIRMATION_SEEDS, seeds=fresh_seeds(CONFIRMATION_SEEDS, scale)
    )
    if not plan:
        return
    root = out / "sweeps"
    extra = next((p.overrides for p in plans if p.kind == "main"), [])
    extra = [o for o in extra if o.startswith(("cache_dir=", "pictures="))]
    stages = confirmation_stages(plan, claims, scale, root, extra)
    print(
        f"reproduce: the confirmation of {len(plan)} claims on fresh seeds, "
        f"{sum(s.n_runs for s in stages)} runs",
        file=sys.stderr,
    )
    settle_all(stages, "confirmation")
    frames = confirmation_frames(plan, claims, root, scale)
    write_confirmation(confirmation_results(plan, frames), out)


class _Tracking:
    """The executor, noting which artifact each submitted job is of (the progress line)."""

    def __init__(self, pool: object, running: dict[str, str], graph: Graph) -> None:
        self.pool, self.running, self.jobs = pool, running, graph.by_id

    @property
    def free(self) -> int:
        return self.pool.free

    def submit(self, payload: dict) -> None:
        self.running[payload["job"]] = self.jobs[payload["job"]].artifact
        self.pool.submit(payload)

    def next_outcome(self, timeout: float) -> dict | None:
        return self.pool.next_outcome(timeout)


def _record(records: Records, s: Settled) -> None:
    """``s`` as a row of jobs.csv."""
    outcome = s.outcome
    start = outcome.get("start")
    end = outcome.get("end")
    base = records.started
    start_s = round(start - base, 3) if start is not None else records.since_start()
    end_s = round(end - base, 3) if end is not None else records.since_start()
    if s.job.kind == GRID:
        run_s = round(end - start, 3) if start is not None and end is not None else float("nan")
    else:
        run_s = logged_run_seconds(s.run_dir) if s.run_dir is not None else float("nan")
    records.add_job(
        JobRecord(
            attempt=records.attempt,
            job=s.job.id,
            stage=s.job.stage,
            artifact=s.job.artifact,
            kind=s.job.kind,
            run_dir=str(s.run_dir or ""),
            after=" ".join(s.job.after),
            worker=str(outcome.get("worker", "")),
            start_s=start_s,
            end_s=end_s,
            run_s=run_s,
            reused=s.status == "reused",
            status=s.status,
        )
    )
    if s.status == "failed" and s.run_dir is not None and outcome.get("error"):
        s.run_dir.mkdir(parents=True, exist_ok=True)
        (s.run_dir / "job_error.txt").write_text(str(outcome["error"]))


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    prefer_small_pages()
    parser = argparse.ArgumentParser(
        prog="python -m shiv.experiments.reproduce",
        description="Run a scope's runs as one queue and write its artifacts, summary.csv "
        "and REPORT.md.",
        epilog="Other arguments (key=value) are overrides for every run.",
    )
    parser.add_argument("--scale", choices=SCALES, default="paper")
    parser.add_argument("--out", type=Path, default=Path("outputs/paper"))
    parser.add_argument(
        "--scope",
        choices=tuple(SCOPES),
        default="study",
        help="paper: the paper's artifacts; study: those, the equal-budget curves and the "
        "ablations (default)",
    )
    parser.add_argument(
        "--launcher",
        choices=LAUNCHERS,
        default="pool",
        help="pool: local worker processes (default); ray: Ray tasks (RAY_ADDRESS, or a "
        "local Ray instance)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=int(os.environ.get("JOBS", DEFAULT_WORKERS)),
        help=f"workers of the local pool (default {DEFAULT_WORKERS}, or JOBS)",
    )
    parser.add_argument("--seeds", type=int, default=None, help="seeds per sweep")
    parser.add_argument(
        "--only", default=None, help=f"comma-separated subset of {', '.join(NAMES)}"
    )
    parser.add_argument(
        "--no-ablations",
        action="store_true",
        help="skip the ablations of the study scope (the REPORT's ablation table is then empty)",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="compute the work every method of a seed shares in every run instead of once "
        f"(default: reuse it from <out>/{CACHE_DIR}; the results are the same)",
    )
    parser.add_argument(
        "--no-confirmation",
        action="store_true",
        help="skip the study's confirmation of its claims on fresh seeds",
    )
    parser.add_argument(
        "--pictures",
        action="store_true",
        help="each run also draws its own pictures (nothing of the reproduction reads them)",
    )
    parser.add_argument("overrides", nargs="*", help="overrides for every run")
    args = parser.parse_intermixed_args(argv)
    only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
    try:
        return reproduce(
            args.scale,
            args.out,
            args.scope,
            args.launcher,
            args.jobs,
            args.seeds,
            only,
            args.overrides,
            ablations=False if args.no_ablations else None,
            cache=not args.no_cache,
            pictures=args.pictures,
            confirm=False if args.no_confirmation else None,
        )
    except ValueError as err:
        print(f"reproduce: {err}", file=sys.stderr)
        return 2
