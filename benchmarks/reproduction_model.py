"""The wall a finished reproduction would take on 2, 4, 8, 16 and 64 workers (prints figures).

A model of the one queue of runs (issue 36, item 5): the reproduction's jobs, each with the
seconds it took and the jobs it waits for, list-scheduled on W workers: a job starts as soon
as every job it waits for is done and a worker is free, the ready jobs taken in the order the
plan lists them. Per-artifact aggregation steps are cheap and count 0 s.

The jobs come from ``<out>/logs/jobs.csv`` (the pipeline's, one row per run job and attempt:
``job``, ``artifact``, ``kind``, ``run_dir``, ``after`` (space-separated job ids),
``worker``, ``start_s``, ``end_s``, ``run_s``, ``reused``). A job's seconds are its slot on
its worker, ``end_s - start_s`` (the run and the job's own overhead: composing its config,
writing its results), from the attempt that computed it (a job only ever found finished:
its reuse's slot); ``--seconds run`` takes ``run_s`` (the run alone) instead. Each job also
costs a worker the dispatch gap between two jobs (``--gap``: by default the mean a single
attempt of ``jobs.csv`` measured, else 0). When the file has start and end times, the
2-worker prediction is printed beside the measured wall: the makespan (the last job's end
less the first job's start) and the whole attempt (``logs/attempts.csv``: start-up, the queue
and the report).

A reproduction without ``jobs.csv`` (the stage-by-stage pipeline) gives its graph from its
run directories: every finished run below ``<out>/sweeps`` is a job, in the order of its
stages (``logs/stages.csv``, else the sweep directories sorted) and then of its directory;
a ``random/seed<N>`` run waits for ``shiv/seed<N>`` of the same sweep directory (a matched
random control waits for the SHIV run it matches), nothing else waits; its seconds are the
run's own (``shiv.experiments.pipeline.timing.run_seconds``: its log's ``run finished in``
line). Its measured wall came through stage barriers, so it is printed for reference only.

    python benchmarks/reproduction_model.py /work/repro/queue1
    python benchmarks/reproduction_model.py outputs/paper --workers 2 4 8 16 64 --seconds run
"""

from __future__ import annotations

import argparse
import heapq
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

WORKERS = (2, 4, 8, 16, 64)
JOBS_FILE = "jobs.csv"
#: A matched random control's run directory and the SHIV run it waits for.
_RANDOM_RUN = re.compile(r"(?P<sweep>.*)/random/(?P<seed>seed[^/]+)$")


@dataclass(frozen=True)
class Schedule:
    """When each job starts and ends (seconds from the start) and on which worker."""

    start: list[float]
    end: list[float]
    worker: list[int]

    @property
    def makespan(self) -> float:
        return max(self.end, default=0.0)


def list_schedule(
    seconds: Sequence[float], after: Sequence[Sequence[int]], workers: int
) -> Schedule:
    """List scheduling of jobs ``0..n-1`` (in the plan's order) on ``workers`` workers.

    Job i takes ``seconds[i]`` and may start once every job in ``after[i]`` has ended. Each
    time workers are free, the ready jobs are started lowest index first, each on the free
    worker with the lowest number; jobs ending at the same moment all end before the next
    are started. Raises ValueError for a dependency on a job that does not exist or a cycle.
    """
    n = len(seconds)
    if any(not (math.isfinite(float(t)) and float(t) >= 0) for t in seconds):
        raise ValueError("every job's seconds must be a finite number >= 0")
    if workers < 1:
        raise ValueError(f"workers={workers} is not allowed: at least 1")
    if len(after) != n:
        raise ValueError("seconds and after must list the same jobs")
    waiting = [0] * n
    dependents: list[list[int]] = [[] for _ in range(n)]
    for i, deps in enumerate(after):
        for d in set(deps):
            if not 0 <= d < n or d == i:
                raise ValueError(f"job {i} waits for job {d}, which is not another job")
            waiting[i] += 1
            dependents[d].append(i)
    ready = [i for i in range(n) if waiting[i] == 0]
    heapq.heapify(ready)
    free = list(range(workers))
    running: list[tuple[float, int, int]] = []
    start, end, worker = [math.nan] * n, [math.nan] * n, [-1] * n
    now, done = 0.0, 0
    while done < n:
        while ready and free:
            i, w = heapq.heappop(ready), heapq.heappop(free)
            start[i], end[i], worker[i] = now, now + float(seconds[i]), w
            heapq.heappush(running, (end[i], i, w))
        if not running:
            raise ValueError("the jobs' dependencies form a cycle")
        now = running[0][0]
        while running and running[0][0] == now:
            _, i, w = heapq.heappop(running)
            heapq.heappush(free, w)
            done += 1
            for j in dependents[i]:
                waiting[j] -= 1
                if waiting[j] == 0:
                    heapq.heappush(ready, j)
    return Schedule(start, end, worker)


def critical_path(seconds: Sequence[float], after: Sequence[Sequence[int]]) -> float:
    """The longest chain of waiting jobs (the wall with unlimited workers)."""
    finish: dict[int, float] = {}
    order = list_schedule(seconds, after, max(1, len(seconds))).start  # any topological order
    for i in sorted(range(len(seconds)), key=lambda j: order[j]):
        finish[i] = float(seconds[i]) + max((finish[d] for d in after[i]), default=0.0)
    return max(finish.values(), default=0.0)


@dataclass
class Jobs:
    """A reproduction's jobs in the plan's order: ids, seconds, what each waits for, and
    what was measured (NaN where unknown)."""

    ids: list[str]
    seconds: list[float]
    after: list[list[int]]
    kinds: list[str]
    source: str
    #: Jobs whose seconds were not recorded (counted as 0 s).
    unknown: int = 0
    #: The mean idle time of a worker between two of its jobs (dispatch: the next job's
    #: config, the queue's bookkeeping), NaN where the file has no start and end times.
    gap_s: float = math.nan
    makespan_s: float = math.nan
    attempts_wall_s: float = math.nan
    attempts: int = 0
    workers_measured: int = 0


def _ids_after(rows: pd.DataFrame) -> tuple[list[str], list[list[int]]]:
    ids = [str(j) for j in rows["job"]]
    index = {job: i for i, job in enumerate(ids)}
    after = []
    for value in rows["after"]:
        names = str(value).split() if isinstance(value, str) else []
        after.append([index[name] for name in names if name in index])
    return ids, after


def jobs_from_csv(out: Path, measure: str = "slot") -> Jobs:
    """The jobs of ``<out>/logs/jobs.csv``: one per job id (its first row gives its place in
    the plan), its seconds from the attempt that computed it (``slot``: end_s - start_s;
    ``run``: run_s), the measured makespan of a single attempt and the attempts' walls."""
    frame = pd.read_csv(out / "logs" / JOBS_FILE)
    reused = frame["reused"].astype(str).str.lower().isin(("true", "1"))
    slot = frame["end_s"] - frame["start_s"]
    took_all = slot if measure == "slot" else frame["run_s"]
    # the attempt that computed a job; a job only ever found finished, its reuse's slot
    took = took_all[reused].groupby(frame["job"][reused]).last()
    took = pd.concat([took, took_all[~reused].groupby(frame["job"][~reused]).last()])
    took = took[~took.index.duplicated(keep="last")]
    first = frame.drop_duplicates("job", keep="first").reset_index(drop=True)
    ids, after = _ids_after(first)
    seconds = [float(took.get(job, math.nan)) for job in ids]
    unknown = sum(1 for t in seconds if not math.isfinite(t))
    seconds = [t if math.isfinite(t) else 0.0 for t in seconds]
    kinds = [str(k) for k in first["kind"]]
    jobs = Jobs(ids, seconds, after, kinds, f"{JOBS_FILE} ({measure})", unknown)
    attempts = frame["attempt"].nunique() if "attempt" in frame else 1
    jobs.attempts = int(attempts)
    if attempts == 1 and frame["start_s"].notna().all() and frame["end_s"].notna().all():
        jobs.makespan_s = float(frame["end_s"].max() - frame["start_s"].min())
    if "worker" in frame:
        jobs.workers_measured = int(frame["worker"].nunique())
    if attempts == 1 and math.isfinite(jobs.makespan_s):
        gaps = []
        for _, mine in frame.sort_values("start_s").groupby("worker"):
            gaps += list(mine["start_s"].to_numpy()[1:] - mine["end_s"].to_numpy()[:-1])
        jobs.gap_s = float(sum(gaps) / len(gaps)) if gaps else math.nan
    walls = out / "logs" / "attempts.csv"
    if walls.is_file():
        jobs.attempts_wall_s = float(pd.read_csv(walls)["wall_s"].sum())
    return jobs


def _stage_dirs(out: Path) -> list[Path]:
    """The sweep directories in the order the reproduction ran them."""
    stages = out / "logs" / "stages.csv"
    if stages.is_file():
        dirs = pd.read_csv(stages)["sweep_dir"].astype(str).tolist()
        return [Path(d) for d in dict.fromkeys(dirs)]
    found = []
    for label in sorted(p for p in (out / "sweeps").glob("*") if p.is_dir()):
        for sweep in sorted(p for p in label.iterdir() if p.is_dir()):
            if sweep.name == "ablations":
                found += sorted(p for p in sweep.iterdir() if p.is_dir())
            else:
                found.append(sweep)
    return found


def jobs_from_runs(out: Path) -> Jobs:
    """The jobs of a reproduction without ``jobs.csv``, from its finished run directories
    (see the module docstring)."""
    from shiv.experiments.pipeline.timing import run_seconds

    ids: list[str] = []
    seconds: list[float] = []
    kinds: list[str] = []
    unknown = 0
    for sweep in _stage_dirs(out):
        runs = sorted(m.parent for m in sweep.rglob("manifest.json"))
        # a sweep's own runs first, then its random control's (the stage order)
        runs.sort(key=lambda r: "/random/" in f"{r.as_posix()}/")
        for run_dir in runs:
            if str(run_dir) in ids:
                continue
            ids.append(str(run_dir))
            took = run_seconds(run_dir)
            unknown += not math.isfinite(took)
            seconds.append(took if math.isfinite(took) else 0.0)
            kinds.append("random" if _RANDOM_RUN.match(run_dir.as_posix()) else "main")
    index = {job: i for i, job in enumerate(ids)}
    after = []
    for job in ids:
        found = _RANDOM_RUN.match(Path(job).as_posix())
        shiv = f"{found['sweep']}/shiv/{found['seed']}" if found else None
        after.append([index[shiv]] if shiv in index else [])
    jobs = Jobs(ids, seconds, after, kinds, "run directories (run_s)", unknown)
    stages = out / "logs" / "stages.csv"
    if stages.is_file():
        jobs.attempts_wall_s = float(pd.read_csv(stages)["wall_s"].sum())
    return jobs


def load_jobs(out: Path, measure: str = "slot") -> Jobs:
    """``jobs.csv`` where the reproduction wrote one, else its run directories."""
    if (out / "logs" / JOBS_FILE).is_file():
        return jobs_from_csv(out, measure)
    return jobs_from_runs(out)


def predictions(jobs: Jobs, workers: Sequence[int], gap_s: float = 0.0) -> pd.DataFrame:
    """One row per worker count: the predicted wall (each job's seconds plus ``gap_s``, a
    worker's dispatch time per job), the lower bounds it sits above (the jobs' seconds
    shared out evenly, the critical path) and the workers' busy share."""
    seconds = [t + gap_s for t in jobs.seconds]
    total = float(sum(seconds))
    path = critical_path(seconds, jobs.after)
    rows = []
    for w in workers:
        wall = list_schedule(seconds, jobs.after, w).makespan
        rows.append(
            {
                "workers": w,
                "wall_s": wall,
                "wall": _clock(wall),
                "busy": total / (w * wall) if wall > 0 else math.nan,
                "bound_even_s": total / w,
                "bound_path_s": path,
            }
        )
    return pd.DataFrame(rows)


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "n/a"
    minutes, s = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{s:02d}"


def report(jobs: Jobs, table: pd.DataFrame, out: Path, gap_s: float = 0.0) -> str:
    """The printed figures: the jobs, the table, and the check against the measured wall."""
    kinds: Mapping[str, int] = pd.Series(jobs.kinds).value_counts().to_dict()
    lines = [
        f"{out}: {len(jobs.ids)} jobs from {jobs.source} "
        f"({', '.join(f'{k} {v}' for k, v in kinds.items())}), "
        f"{sum(jobs.seconds):.0f} s of jobs in all (+ {gap_s:.2f} s of dispatch each), "
        f"{sum(1 for a in jobs.after if a)} waiting for another"
        + (f"; {jobs.unknown} without recorded seconds, counted as 0 s" if jobs.unknown else ""),
        table.to_string(
            index=False,
            formatters={
                "wall_s": "{:.0f}".format,
                "busy": "{:.0%}".format,
                "bound_even_s": "{:.0f}".format,
                "bound_path_s": "{:.0f}".format,
            },
        ),
    ]
    two = table.loc[table["workers"] == 2, "wall_s"]
    if len(two) and math.isfinite(jobs.makespan_s):
        predicted = float(two.iloc[0])
        lines.append(
            f"2 workers: predicted {predicted:.0f} s, measured {jobs.makespan_s:.0f} s from the "
            f"first job's start to the last one's end on {jobs.workers_measured} workers "
            f"(predicted / measured {predicted / jobs.makespan_s:.3f})"
        )
    if math.isfinite(jobs.attempts_wall_s):
        what = "the attempts' wall" if jobs.source.startswith(JOBS_FILE) else "the stages' wall"
        lines.append(f"{what} (start-up and report included): {jobs.attempts_wall_s:.0f} s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="a finished reproduction's --out directory")
    parser.add_argument("--workers", type=int, nargs="+", default=list(WORKERS))
    parser.add_argument(
        "--seconds",
        choices=("slot", "run"),
        default="slot",
        help="a job's seconds from jobs.csv: its slot on its worker (default) or its run alone",
    )
    parser.add_argument(
        "--gap",
        default="measured",
        help="seconds a worker spends between two jobs (default: the mean jobs.csv measured, "
        "else 0); a cluster's may differ",
    )
    args = parser.parse_args(argv)
    jobs = load_jobs(args.out, args.seconds)
    if args.gap == "measured":
        gap = jobs.gap_s if math.isfinite(jobs.gap_s) else 0.0
    else:
        gap = float(args.gap)
    print(report(jobs, predictions(jobs, args.workers, gap), args.out, gap))
    if gap:
        bare = predictions(jobs, [2], 0.0)["wall_s"].iloc[0]
        print(f"2 workers without the dispatch gap: {bare:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
