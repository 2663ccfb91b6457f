"""The reproduction's driver: run every stage in order, aggregate, report, resumably.

Runs each stage of :func:`shiv.experiments.pipeline.plan.plan_all` through a Hydra launcher
plugin (joblib by default; Ray or submitit when asked), then aggregates the saved results
into the artifacts, ``ablations.csv``, ``summary.csv`` and ``REPORT.md``
(:mod:`shiv.experiments.report`), and prints the time table
(:mod:`shiv.experiments.pipeline.timing`). ``python -m shiv.experiments.reproduce`` is its
command line.

Resuming: a run that finds a ``results.csv`` of its own config hash in its directory returns
it without recomputing (:mod:`shiv.app.run_identity`). Results are written atomically as a
run's last step and aggregation reads nothing else, so a killed reproduction leaves only
finished runs behind, and re-running the same command computes just the missing ones and
writes the same artifacts. A stage whose every run is finished is not launched at all
(:mod:`shiv.experiments.pipeline.finished_stages` makes each job's check here, without the
launcher's second a job). One reproduction writes an output directory at a time
(:class:`OutputLock`).

Anything after the options is passed to every ``shiv-run`` call, e.g. launcher settings::

    python -m shiv.experiments.reproduce --launcher submitit_slurm \\
        hydra.launcher.partition=gpu hydra.launcher.timeout_min=120
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

import pandas as pd
from filelock import FileLock, Timeout

from shiv.app.memory import prefer_small_pages
from shiv.experiments.artifacts import aggregate
from shiv.experiments.pipeline.finished_stages import skip_if_finished
from shiv.experiments.pipeline.launch import run_sweep, sweep_env
from shiv.experiments.pipeline.plan import LAUNCHERS, SCALES, SweepPlan, plan_all, progress_dirs
from shiv.experiments.pipeline.progress import SweepProgress
from shiv.experiments.pipeline.stages import (
    STAGES_FILE,
    earlier_stages,
    record_end,
    stage_log,
    stage_row,
    write_stages,
)
from shiv.experiments.pipeline.timing import format_timing, timing_table, write_timing
from shiv.experiments.registry import NAMES
from shiv.experiments.report.ablations import ablation_table, write_ablation_table
from shiv.experiments.report.document import write_report
from shiv.experiments.report.summary import build_summary, write_summary


def _raise_on_sigterm(signum: int, _frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def write_outputs(
    out: Path,
    done: dict[str, Path],
    scale: str,
    ablation_dirs: dict[str, Path] | None = None,
    failed: list[str] | None = None,
) -> None:
    """Aggregate every finished sweep into ``out``, then ``ablations.csv``, ``summary.csv``
    and ``REPORT.md``.

    Only sweeps that completed are re-aggregated: the artifacts of a failed sweep are left
    as an earlier reproduction wrote them, its rows of an existing ``summary.csv`` are kept
    (not replaced by "n/a"), and the report lists what this reproduction did not re-run.
    """
    for name, sweep_dir in done.items():
        aggregate(name, sweep_dir, out)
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


def start_stamp(directory: Path) -> float:
    """Write ``directory/.started`` and return its modification time: the reproduction's
    start on the clock of the file system the runs write to (which may be a cluster's)."""
    directory.mkdir(parents=True, exist_ok=True)
    stamp = directory / ".started"
    stamp.write_text(f"{time.time()}\n")
    return stamp.stat().st_mtime


def reproduce(
    scale: str = "paper",
    out: str | Path = "outputs/paper",
    launcher: str = "joblib",
    seeds: int | None = None,
    only: list[str] | None = None,
    extra: list[str] | None = None,
    progress: bool | None = None,
    ablations: bool = True,
    cache: bool = True,
) -> int:
    """Run the sweeps, aggregate and report. Returns 0, or 1 if a sweep failed.

    ``cache``: every run reuses the work the methods of a seed share from
    ``<out>/cache`` (:mod:`shiv.app.cache`; the results are the same without it).
    """
    if scale not in SCALES:
        raise ValueError(f"scale={scale!r} is not allowed: one of {SCALES}")
    names = list(only) if only else list(NAMES)
    unknown = sorted(set(names) - set(NAMES))
    if unknown:
        raise ValueError(f"unknown sweeps {unknown}: choose from {list(NAMES)}")
    out = Path(out)
    root = out / "sweeps"
    extra = [*([cache_override(out)] if cache else []), *(extra or [])]
    plans = plan_all(names, scale, root, launcher, seeds, extra, ablations)
    total = sum(p.n_runs for p in plans)
    print(
        f"reproduce: {len(plans)} sweeps, {total} runs at scale={scale} with "
        f"hydra/launcher={launcher}; runs in {root}, logs in {out / 'logs'}",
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
        return _reproduce_locked(plans, out, root, scale, launcher, total, progress)
    finally:
        lock.release()


def _reproduce_locked(
    plans: list[SweepPlan],
    out: Path,
    root: Path,
    scale: str,
    launcher: str,
    total: int,
    progress: bool | None,
) -> int:
    env = sweep_env(launcher)
    started = time.perf_counter()
    stages = earlier_stages(out / "logs" / STAGES_FILE)
    running: tuple[SweepPlan, float] | None = None
    done: dict[str, Path] = {}
    ablation_dirs: dict[str, Path] = {}
    failed: list[str] = []
    previous = signal.signal(signal.SIGTERM, _raise_on_sigterm)
    try:
        with SweepProgress(
            progress_dirs(plans),
            description=f"reproduce ({scale})",
            disable=None if progress is None else not progress,
            since=start_stamp(out / "logs"),
        ) as bar:
            for plan in plans:
                if plan.kind == "random" and plan.artifact not in done:
                    bar.write(f"reproduce: {plan.name} skipped: its SHIV runs did not finish")
                    failed.append(plan.name)
                    continue
                if plan.kind == "ablation_random" and plan.ablation not in ablation_dirs:
                    bar.write(f"reproduce: {plan.name} skipped: the ablation's runs did not finish")
                    failed.append(plan.name)
                    continue
                bar.set_stage(plan.name)
                t0 = time.perf_counter()
                running = plan, t0
                if skip_if_finished(plan.sweep_dir, plan.overrides, plan.jobs):
                    code, status = 0, "already finished, not launched"
                else:
                    stages.append(stage_row(plan, float("nan"), None))
                    write_stages(stages, out / "logs" / STAGES_FILE)
                    code = run_sweep(plan, stage_log(out / "logs", plan.name), env)
                    status = "done" if code == 0 else f"FAILED (exit {code})"
                finished = bar.refresh()
                wall_s = time.perf_counter() - t0
                bar.write(
                    f"reproduce: {plan.name} {status} in {wall_s:.0f} s; "
                    f"{finished}/{total} runs finished"
                )
                running = None
                record_end(stages, stage_row(plan, wall_s, code))
                write_stages(stages, out / "logs" / STAGES_FILE)
                if code != 0:
                    failed.append(plan.name)
                elif plan.kind == "main":
                    done[plan.name] = plan.sweep_dir
                elif plan.kind == "ablation":
                    ablation_dirs[plan.name.removeprefix("ablation:")] = plan.sweep_dir
    except KeyboardInterrupt:
        if running is not None:
            plan, t0 = running
            record_end(stages, stage_row(plan, time.perf_counter() - t0, 130))
            write_stages(stages, out / "logs" / STAGES_FILE)
        print(
            "reproduce: interrupted; finished runs are kept, run the same command to resume",
            file=sys.stderr,
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    out.mkdir(parents=True, exist_ok=True)
    if not done:
        print(
            f"reproduce: no sweep completed; the artifacts in {out} are left as they were",
            file=sys.stderr,
        )
        for name in failed:
            log = stage_log(out / "logs", name)
            print(f"reproduce: sweep {name} failed; see {log}", file=sys.stderr)
        return 1
    write_outputs(out, done, scale, ablation_dirs, failed)
    print_timing(out)
    print(
        f"reproduce: artifacts, summary.csv and REPORT.md in {out} "
        f"({time.perf_counter() - started:.0f} s in all)",
        file=sys.stderr,
    )
    for name in failed:
        log = stage_log(out / "logs", name)
        print(f"reproduce: sweep {name} failed; see {log}", file=sys.stderr)
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    prefer_small_pages()
    parser = argparse.ArgumentParser(
        prog="python -m shiv.experiments.reproduce",
        description="Run every paper sweep and write its artifacts, summary.csv and REPORT.md.",
        epilog="Other arguments (key=value) are passed to every shiv-run call, e.g. "
        "hydra.launcher.partition=gpu for submitit_slurm.",
    )
    parser.add_argument("--scale", choices=SCALES, default="paper")
    parser.add_argument("--out", type=Path, default=Path("outputs/paper"))
    parser.add_argument(
        "--launcher",
        default="joblib",
        help=f"a hydra/launcher option: {', '.join(LAUNCHERS)} (default joblib, every core)",
    )
    parser.add_argument("--seeds", type=int, default=None, help="seeds per sweep")
    parser.add_argument(
        "--only", default=None, help=f"comma-separated subset of {', '.join(NAMES)}"
    )
    parser.add_argument(
        "--no-ablations",
        action="store_true",
        help="skip the ablation sweeps (the REPORT's ablation table is then empty)",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="compute the work every method of a seed shares in every run instead of once "
        f"(default: reuse it from <out>/{CACHE_DIR}; the results are the same)",
    )
    parser.add_argument("overrides", nargs="*", help="Hydra overrides for every shiv-run call")
    args = parser.parse_intermixed_args(argv)
    only = [s.strip() for s in args.only.split(",") if s.strip()] if args.only else None
    try:
        return reproduce(
            args.scale,
            args.out,
            args.launcher,
            args.seeds,
            only,
            args.overrides,
            ablations=not args.no_ablations,
            cache=not args.no_cache,
        )
    except ValueError as err:
        print(f"reproduce: {err}", file=sys.stderr)
        return 2
