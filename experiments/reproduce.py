"""``python -m shiv.experiments.reproduce``: every figure and table of the paper, resumably.

Runs each paper sweep (``conf/sweep/<artifact>.yaml``, for every artifact of
:mod:`shiv.experiments.registry`, in its order) as one ``shiv-run -m`` multirun in a
subprocess, through a Hydra launcher plugin (joblib by default; Ray or submitit when asked),
then aggregates the saved results into the artifacts, ``summary.csv`` and ``REPORT.md``.

Stages, in order: each paper sweep; after each learning-curve sweep (Fig. 3, 4, 5) its
random control, the same sweep with ``method=random`` and ``method.match_dir`` pointing at
the sweep's SHIV runs, so that on every seed it asks as many states as SHIV at every
iteration (its runs land beside the others, in ``random/seed<N>``); then the ablations of
:mod:`shiv.experiments.ablations` (``--no-ablations`` skips them), each into its own
directory ``<out>/sweeps/<scale>/ablations/<name>``, an ablation of a learning curve followed
by its own random control matched to the ablation's SHIV runs (skipped, and said, when the
ablation's sweep failed).

Resuming: every sweep writes to a fixed directory ``<out>/sweeps/<scale>/<artifact>`` with
job subdirectories named after the swept values, and a run that finds a ``results.csv`` of
its own config hash there returns it without recomputing (:mod:`shiv.app.run_identity`).
Results are written atomically as a run's last step and aggregation reads nothing else, so a
killed reproduction leaves only finished runs behind, and re-running the same command
computes just the missing ones and writes the same artifacts. A stage whose every run is
finished is not launched at all (:mod:`shiv.experiments.finished_stages` makes each job's
check here, without the launcher's second a job). Runs of another scale or seed count go to
another directory, so they are never mixed into an aggregate.

Anything after the options is passed to every ``shiv-run`` call, e.g. launcher settings::

    python -m shiv.experiments.reproduce --launcher submitit_slurm \\
        hydra.launcher.partition=gpu hydra.launcher.timeout_min=120
"""

from __future__ import annotations

import argparse
import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from filelock import FileLock, Timeout
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import RangeSweep

from shiv.app.memory import prefer_small_pages
from shiv.atomic import write_csv_atomic
from shiv.experiments.ablations import ABLATIONS, Ablation, ablation_table, write_ablation_table
from shiv.experiments.artifacts import aggregate, kind_of
from shiv.experiments.finished_stages import skip_if_finished
from shiv.experiments.progress import SweepProgress
from shiv.experiments.registry import NAMES, compose_sweep, expand, jobs
from shiv.experiments.report import write_report
from shiv.experiments.summary import build_summary, write_summary
from shiv.experiments.timing import (
    STAGES_FILE,
    format_timing,
    log_wall_seconds,
    stage_log,
    timing_table,
    write_timing,
)

SCALES = ("paper", "quick")
LAUNCHERS = ("joblib", "ray", "submitit_local", "submitit_slurm")
#: Seeds (tracks, trials, start poses) per sweep at quick scale; paper scale uses the sweep's.
QUICK_SEEDS = 3


@dataclass
class SweepPlan:
    """One sweep to launch: where it writes and the ``shiv-run -m`` overrides that say how."""

    name: str
    sweep_dir: Path
    n_runs: int
    overrides: list[str] = field(default_factory=list)
    #: The paper sweep it runs or modifies (``name`` is the stage: ``<artifact>``,
    #: ``<artifact>+random``, ``ablation:<name>`` or ``ablation:<name>+random``).
    artifact: str = ""
    #: ``main``, ``random``, ``ablation`` or ``ablation_random``.
    kind: str = "main"
    #: The ablation an ``ablation`` or ``ablation_random`` stage belongs to.
    ablation: str = ""
    #: The sweeper's parameters of every job (e.g. ``{"method": "shiv", "seed": "2"}``).
    jobs: list[dict[str, str]] = field(default_factory=list)

    def command(self) -> list[str]:
        """The subprocess command: ``shiv-run -m`` through :mod:`shiv.experiments.sweep_process`,
        which takes its workers down with it when the reproduction dies."""
        return [sys.executable, "-m", "shiv.experiments.sweep_process", "-m", *self.overrides]


def first_seeds(value: str, n_seeds: int) -> str:
    """The first ``n_seeds`` of a sweep's seed parameter: ``range(a,a+n)`` for a range of
    step 1, else the comma list of its first values."""
    (override,) = OverridesParser.create().parse_overrides([f"seed={value}"])
    sweep = override.value()
    if isinstance(sweep, RangeSweep) and sweep.step == 1:
        return f"range({int(sweep.start)},{int(sweep.start) + n_seeds})"
    return ",".join(expand("seed", value)[:n_seeds])


def plan_sweep(
    name: str,
    scale: str,
    root: Path,
    launcher: str,
    seeds: int | None,
    extra: list[str],
    *,
    methods: tuple[str, ...] | None = None,
    more: tuple[str, ...] = (),
    directory: str | None = None,
    n_seeds: int | None = None,
) -> SweepPlan:
    """The launch of sweep ``name`` at ``scale`` below ``root``.

    ``seeds`` (default: the sweep's seeds at paper scale, :data:`QUICK_SEEDS` at quick
    scale) replaces the sweep's seed range by its first ``seeds`` values; a seed count other
    than the scale's default gets its own directory so aggregates never mix seed sets.
    ``methods`` replaces the sweep's method list, ``more`` adds overrides to every job,
    ``directory`` (default ``name``) is the sweep's directory below ``root/<scale label>``,
    and ``n_seeds`` (at most the run's seed count) runs only the first ``n_seeds`` seeds.
    """
    spec = compose_sweep(name)
    params = dict(spec.params)
    sweep_seeds = len(expand("seed", params["seed"]))
    default_seeds = sweep_seeds if scale == "paper" else QUICK_SEEDS
    run_seeds = default_seeds if seeds is None else seeds
    if run_seeds < 1:
        raise ValueError(f"seeds={run_seeds} is not allowed: at least one seed per sweep")
    label = scale if run_seeds == default_seeds else f"{scale}-{run_seeds}seeds"
    if n_seeds is not None and n_seeds < run_seeds:
        run_seeds = n_seeds
    sweep_dir = (root / label / (directory or name)).resolve()
    overrides = [
        f"sweep={name}",
        f"scale={scale}",
        f"hydra/launcher={launcher}",
        f"hydra.sweep.dir={sweep_dir}",
    ]
    if spec.subdir is not None:
        overrides.append(f"hydra.sweep.subdir={spec.subdir}")
    if run_seeds != sweep_seeds:
        params["seed"] = first_seeds(params["seed"], run_seeds)
        overrides.append(f"hydra.sweeper.params.seed='{params['seed']}'")
    if methods is not None:
        params["method"] = ",".join(methods)
        overrides.append(f"hydra.sweeper.params.method='{params['method']}'")
        if len(methods) == 1:
            # The primary config too, so that method-specific overrides (e.g. the random
            # control's method.match_dir) apply to a config that has them.
            overrides.append(f"method={methods[0]}")
    if spec.aggregates:
        overrides.append("~hydra.callbacks.aggregate")
    job_list = jobs(params)
    return SweepPlan(
        name, sweep_dir, len(job_list), [*overrides, *more, *extra], artifact=name, jobs=job_list
    )


def plan_random_control(
    main: SweepPlan, scale: str, root: Path, launcher: str, seeds: int | None, extra: list[str]
) -> SweepPlan:
    """The random control of a learning-curve sweep: the same sweep directory and seeds,
    ``method=random`` matched per iteration to the sweep's SHIV runs of the same seed."""
    plan = plan_sweep(
        main.artifact,
        scale,
        root,
        launcher,
        seeds,
        extra,
        methods=("random",),
        more=(f"method.match_dir={main.sweep_dir / 'shiv'}",),
    )
    plan.name, plan.kind = f"{main.artifact}+random", "random"
    return plan


def ablation_seeds(ablation: Ablation, scale: str, seeds: int | None) -> int | None:
    """How many of the run's seeds an ablation uses: its ``paper_seeds`` at paper scale
    (unless ``--seeds`` says otherwise), else all (None)."""
    return ablation.paper_seeds if scale == "paper" and seeds is None else None


def ablation_directory(ablation: Ablation, n_seeds: int | None) -> str:
    """``ablations/<name>``, or ``ablations/<name>-<n>seeds`` when it runs fewer seeds."""
    return ablation.directory + (f"-{n_seeds}seeds" if n_seeds else "")


def plan_ablation(
    ablation: Ablation, scale: str, root: Path, launcher: str, seeds: int | None, extra: list[str]
) -> SweepPlan:
    """An ablation's sweep: its artifact's sweep with the ablation's methods and overrides,
    into ``ablations/<name>`` (``ablations/<name>-<n>seeds`` when it runs fewer seeds)."""
    n_seeds = ablation_seeds(ablation, scale, seeds)
    methods = ablation.methods if "method" in compose_sweep(ablation.artifact).params else None
    plan = plan_sweep(
        ablation.artifact,
        scale,
        root,
        launcher,
        seeds,
        extra,
        methods=methods,
        more=ablation.overrides,
        directory=ablation_directory(ablation, n_seeds),
        n_seeds=n_seeds,
    )
    plan.name, plan.kind, plan.ablation = f"ablation:{ablation.name}", "ablation", ablation.name
    return plan


def plan_ablation_random_control(
    ablation_plan: SweepPlan,
    ablation: Ablation,
    scale: str,
    root: Path,
    launcher: str,
    seeds: int | None,
    extra: list[str],
) -> SweepPlan:
    """The random control of ``ablation`` (planned as ``ablation_plan``): the ablation's
    directory and seeds, ``method=random`` matched per iteration to the ablation's SHIV runs
    of the same seed, under the ablation's overrides other than SHIV's own
    (:attr:`~shiv.experiments.ablations.Ablation.control_overrides`)."""
    n_seeds = ablation_seeds(ablation, scale, seeds)
    sweep_dir = ablation_plan.sweep_dir
    plan = plan_sweep(
        ablation.artifact,
        scale,
        root,
        launcher,
        seeds,
        extra,
        methods=("random",),
        more=(*ablation.control_overrides, f"method.match_dir={sweep_dir / 'shiv'}"),
        directory=ablation_directory(ablation, n_seeds),
        n_seeds=n_seeds,
    )
    plan.name, plan.kind = f"ablation:{ablation.name}+random", "ablation_random"
    plan.ablation = ablation.name
    return plan


def plan_all(
    names: list[str],
    scale: str,
    root: Path,
    launcher: str,
    seeds: int | None,
    extra: list[str],
    ablations: bool = True,
) -> list[SweepPlan]:
    """Every stage of a reproduction of ``names``, in launch order."""
    plans = []
    for name in names:
        main = plan_sweep(name, scale, root, launcher, seeds, extra)
        plans.append(main)
        if kind_of(name).random_control:
            plans.append(plan_random_control(main, scale, root, launcher, seeds, extra))
    if ablations:
        for a in ABLATIONS:
            if a.artifact not in names:
                continue
            plan = plan_ablation(a, scale, root, launcher, seeds, extra)
            plans.append(plan)
            if a.has_random_control:
                plans.append(
                    plan_ablation_random_control(plan, a, scale, root, launcher, seeds, extra)
                )
    return plans


def progress_dirs(plans: list[SweepPlan]) -> list[tuple[Path, int]]:
    """(directory, jobs) for the progress bar: stages sharing a directory add their jobs."""
    jobs: dict[Path, int] = {}
    for plan in plans:
        jobs[plan.sweep_dir] = jobs.get(plan.sweep_dir, 0) + plan.n_runs
    return list(jobs.items())


_LIBC = ctypes.CDLL(None) if sys.platform.startswith("linux") else None
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM it when the reproduction dies, even by SIGKILL.

    Only the prctl call runs between fork and exec (libc is loaded beforehand), which keeps
    the hook safe while the progress thread runs.
    """
    if _LIBC is not None:
        _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _stop(proc: subprocess.Popen, grace_s: float = 10.0) -> None:
    """Terminate a sweep's process group (launcher and its workers), then kill it."""
    for sig, wait in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def run_sweep(plan: SweepPlan, log_path: Path, env: dict[str, str]) -> int:
    """Launch one sweep and wait; its output is appended to ``log_path`` under a header line
    per attempt. Returns the exit code.

    The sweep runs in its own process group so that an interrupt stops the launcher and
    every worker it started, and nothing is left computing behind a stopped reproduction.
    """
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "a") as log:
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        log.write(f"=== attempt started {stamp} (reproduction pid {os.getpid()})\n")
        log.write(" ".join(plan.command()) + "\n")
        log.flush()
        proc = subprocess.Popen(
            plan.command(),
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
            process_group=0,
            preexec_fn=_die_with_parent,
        )
        try:
            return proc.wait()
        except BaseException:
            _stop(proc)
            raise


def _raise_on_sigterm(signum: int, _frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def sweep_env(launcher: str) -> dict[str, str]:
    """The environment of a sweep subprocess."""
    env = {**os.environ, "HYDRA_FULL_ERROR": "1", "PYTHONUNBUFFERED": "1"}
    if launcher.startswith("ray"):
        env.setdefault("RAY_AUTH_MODE", "disabled")
    return env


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


#: ``exit_code`` of an attempt whose process ended without recording its end (a machine or
#: session that stopped, ``kill -9``): the next invocation finds its line still open.
CUT = -9


def stage_row(plan: SweepPlan, wall_s: float, code: int | None) -> dict[str, object]:
    """One stage's line of :data:`STAGES_FILE`; ``code=None`` (wall NaN) marks an attempt
    that has started and not yet ended."""
    return {
        "stage": plan.name,
        "artifact": plan.artifact,
        "kind": plan.kind,
        "sweep_dir": str(plan.sweep_dir),
        "runs": plan.n_runs,
        "wall_s": round(wall_s, 3),
        "exit_code": float("nan") if code is None else code,
    }


def earlier_stages(path: Path) -> list[dict[str, object]]:
    """The rows of ``logs/stages.csv`` that earlier invocations wrote (none if it is missing
    or unreadable): a resumed reproduction keeps them, so its time table counts every
    attempt's wall time, not the last one's.

    A line still open (an attempt cut before it could record its end) is closed here, before
    the stage's log gets a new attempt: its wall time is that log's last attempt, from its
    start line to the log's last write, and its exit code :data:`CUT`.
    """
    try:
        rows = pd.read_csv(path).to_dict("records")
    except (OSError, ValueError):
        return []
    for row in rows:
        if pd.isna(row.get("exit_code")):
            seconds = log_wall_seconds(stage_log(path.parent, str(row["stage"])))
            row["wall_s"] = round(seconds, 3) if seconds == seconds else 0.0
            row["exit_code"] = CUT
    return rows


def record_end(stages: list[dict[str, object]], row: dict[str, object]) -> None:
    """Put a stage's finished ``row`` in ``stages``: in place of its open line when the
    attempt recorded one (it was launched), else at the end (found finished, not launched)."""
    last = stages[-1] if stages else None
    if last is not None and last["stage"] == row["stage"] and pd.isna(last["exit_code"]):
        stages[-1] = row
    else:
        stages.append(row)


def write_stages(stages: list[dict[str, object]], path: Path) -> None:
    """The stages launched so far and their wall times (``logs/stages.csv``); an open
    line's exit code is empty."""
    frame = pd.DataFrame(stages)
    frame["exit_code"] = frame["exit_code"].astype("Int64")
    write_csv_atomic(frame, path)


def print_timing(out: Path) -> None:
    """The time table of the runs (:mod:`shiv.experiments.timing`), written to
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


if __name__ == "__main__":
    sys.exit(main())
