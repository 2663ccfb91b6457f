"""Where a reproduction's time went: per stage and artifact, and the whole.

For every stage of a finished (or partly finished) reproduction in ``<out>`` (a paper sweep,
its random control, an ablation, a bandwidth search's grid) and every artifact: the runs,
their seconds (``run_s``: what each run's log says on finishing, one process's elapsed
time; a grid point's, its job's), the wall seconds the stage's jobs spanned (``wall_s``:
from the first start to the last end of the jobs it ran, summed over the invocations), and
the share of the runs' seconds spent in roll-outs, the supervisor, policy fits, selector
fits and scores, the audit and the evaluation episodes (results.csv's ``time_*`` columns;
``other`` is the rest: D0, C_sup, building the domain, pictures). Stages run side by side,
so their walls overlap; the whole's wall (``artifact = all``) is the invocations' own,
from ``logs/attempts.csv`` (:mod:`shiv.experiments.pipeline.records`), and with every
worker busy it is the run seconds over the workers. A reproduction without a job table
(from before the queue) gets its runs from its sweep directories and no walls. Writes
``<out>/timing.csv`` and prints the table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.pipeline.jobs import GRID
from shiv.experiments.pipeline.records import logged_run_seconds, read_attempts, read_jobs

TIMING_FILE = "timing.csv"
#: The phases of an iteration (results.csv's ``time_<phase>_s``), in the table's order.
PHASES = (
    "rollout",
    "supervisor",
    "policy_fit",
    "selector_fit",
    "selector_score",
    "audit",
    "eval",
)
COLUMNS = (
    "artifact",
    "stage",
    "runs",
    "run_s",
    "wall_s",
    *(f"share_{p}" for p in PHASES),
    "share_other",
)
#: The kinds of the ablations' stages, which the table counts under ``ablations``, and of
#: the confirmation's, under ``confirmation``.
ABLATION_KINDS = ("ablation", "ablation_random")
CONFIRMATION_KINDS = ("confirmation", "confirmation_random")


def run_seconds(run_dir: Path) -> float:
    """A finished run's seconds: what its log says, else its ``.hydra`` record (the job's
    start) to its manifest (NaN without either)."""
    if (seconds := logged_run_seconds(run_dir)) == seconds:
        return seconds
    start = run_dir / ".hydra" / "config.yaml"
    end = run_dir / "manifest.json"
    if not (start.is_file() and end.is_file()):
        return float("nan")
    return max(0.0, end.stat().st_mtime - start.stat().st_mtime)


def phase_seconds(run_dir: Path) -> dict[str, float]:
    """The seconds a finished run's results.csv gives each phase (0 where it has none)."""
    try:
        frame = pd.read_csv(Path(run_dir) / "results.csv")
    except (OSError, ValueError):
        return dict.fromkeys(PHASES, 0.0)
    return {
        phase: float(frame[f"time_{phase}_s"].sum()) if f"time_{phase}_s" in frame else 0.0
        for phase in PHASES
    }


def run_rows(sweep_dir: Path) -> pd.DataFrame:
    """One row per finished run below ``sweep_dir``: its method, seconds and phase sums."""
    rows = []
    for results in sorted(Path(sweep_dir).rglob("results.csv")):
        run_dir = results.parent
        if not (run_dir / "manifest.json").is_file():
            continue
        frame = pd.read_csv(results)
        method = str(frame["method"].iloc[0]) if "method" in frame and len(frame) else ""
        rows.append(
            {
                "run_dir": str(run_dir),
                "method": method,
                "run_s": run_seconds(run_dir),
                **phase_seconds(run_dir),
            }
        )
    return pd.DataFrame(rows, columns=["run_dir", "method", "run_s", *PHASES])


def job_rows(out: Path) -> pd.DataFrame:
    """One row per job of the reproduction in ``out`` (its last settling): its artifact and
    stage, its run's seconds and phase sums, and each invocation's start and end of it."""
    jobs = read_jobs(out / "logs")
    if jobs.empty:
        return pd.DataFrame()
    last = jobs.drop_duplicates("job", keep="last").copy()
    last = last[last["status"].isin(["done", "reused"])]
    last["stage"] = [
        f"{stage}:grid" if kind == GRID else stage
        for stage, kind in zip(last["stage"], last["kind"], strict=True)
    ]
    last.loc[last["kind"].isin(ABLATION_KINDS), "artifact"] = "ablations"
    last.loc[last["kind"].isin(CONFIRMATION_KINDS), "artifact"] = "confirmation"
    seconds, phases = [], []
    for row in last.itertuples(index=False):
        if row.kind == GRID:
            seconds.append(float(row.run_s))
            phases.append(dict.fromkeys(PHASES, 0.0))
        else:
            seconds.append(run_seconds(Path(row.run_dir)))
            phases.append(phase_seconds(Path(row.run_dir)))
    last["run_s"] = seconds
    for phase in PHASES:
        last[phase] = [p[phase] for p in phases]
    return last


def _walls(jobs: pd.DataFrame, ran: pd.DataFrame) -> float:
    """The wall seconds ``jobs`` spanned: per invocation, from the first start to the last
    end of those it ran (``ran``: every row of jobs.csv), summed."""
    mine = ran[ran["job"].isin(set(jobs["job"])) & (ran["status"] == "done")]
    if mine.empty:
        return 0.0
    spans = mine.groupby("attempt").agg(start=("start_s", "min"), end=("end_s", "max"))
    return float((spans["end"] - spans["start"]).sum())


def _summary(artifact: str, stage: str, runs: pd.DataFrame, wall_s: float) -> dict:
    seconds_in_runs = float(runs["run_s"].sum()) if len(runs) else 0.0
    row: dict = {"artifact": artifact, "stage": stage, "runs": len(runs)}
    row["run_s"] = seconds_in_runs
    row["wall_s"] = wall_s
    spent = 0.0
    for phase in PHASES:
        seconds = float(runs[phase].sum()) if len(runs) else 0.0
        spent += seconds
        row[f"share_{phase}"] = seconds / seconds_in_runs if seconds_in_runs > 0 else float("nan")
    rest = max(0.0, seconds_in_runs - spent)
    row["share_other"] = rest / seconds_in_runs if seconds_in_runs > 0 else float("nan")
    return row


def _from_directories(out: Path) -> pd.DataFrame:
    """The runs of a reproduction without a job table, per sweep directory (no walls)."""
    rows = []
    for label in sorted(p for p in (out / "sweeps").glob("*") if p.is_dir()):
        for sweep_dir in sorted(p for p in label.iterdir() if p.is_dir()):
            artifact = "ablations" if sweep_dir.name == "ablations" else sweep_dir.name
            runs = run_rows(sweep_dir)
            runs["artifact"], runs["stage"] = artifact, sweep_dir.name
            rows.append(runs)
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def timing_table(out: str | Path) -> pd.DataFrame:
    """The time table of the reproduction in ``out``: a row per stage, then a row per
    artifact over its stages (``stage`` = ``all``), then the whole (``artifact`` = ``all``)."""
    out = Path(out)
    runs = job_rows(out)
    recorded = not runs.empty
    if not recorded:
        runs = _from_directories(out)
    if runs.empty:
        raise ValueError(f"{out} holds no run of a reproduction (no {out / 'logs' / 'jobs.csv'})")
    ran = read_jobs(out / "logs")
    nan = float("nan")
    rows = []
    for (artifact, stage), part in runs.groupby(["artifact", "stage"], sort=False):
        rows.append(_summary(artifact, stage, part, _walls(part, ran) if recorded else nan))
    for artifact, part in runs.groupby("artifact", sort=False):
        if part["stage"].nunique() > 1:
            rows.append(_summary(artifact, "all", part, _walls(part, ran) if recorded else nan))
    attempts = read_attempts(out / "logs")
    whole = float(attempts["wall_s"].sum()) if recorded and len(attempts) else nan
    rows.append(_summary("all", "all", runs, whole))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def write_timing(table: pd.DataFrame, out: str | Path) -> Path:
    """``<out>/timing.csv``, atomically."""
    return write_csv_atomic(table, Path(out) / TIMING_FILE)


def format_timing(table: pd.DataFrame) -> str:
    """The table as aligned text: seconds to 0.1 s, shares in per cent."""
    shown = table.copy()
    for column in ("run_s", "wall_s"):
        shown[column] = shown[column].map(lambda v: f"{v:.1f}")
    for column in [c for c in shown.columns if c.startswith("share_")]:
        shown[column] = shown[column].map(lambda v: "n/a" if pd.isna(v) else f"{100 * v:.0f}%")
    shown.columns = [c.removeprefix("share_") for c in shown.columns]
    return shown.to_string(index=False)


def format_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown (BENCHMARKS.md)."""
    shown = table.copy()
    for column in ("run_s", "wall_s"):
        shown[column] = shown[column].map(lambda v: f"{v:.0f}")
    for column in [c for c in shown.columns if c.startswith("share_")]:
        shown[column] = shown[column].map(lambda v: "n/a" if pd.isna(v) else f"{100 * v:.0f} %")
    shown.columns = [c.removeprefix("share_") for c in shown.columns]
    header = "| " + " | ".join(shown.columns) + " |"
    rule = "|" + "|".join("---" for _ in shown.columns) + "|"
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in shown.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        prog="python -m shiv.experiments.timing",
        description="Print (and write timing.csv) where a reproduction's time went.",
    )
    parser.add_argument("out", type=Path, help="the reproduction's output directory")
    parser.add_argument("--markdown", action="store_true", help="print Markdown instead")
    parser.add_argument("--no-write", action="store_true", help=f"do not write <out>/{TIMING_FILE}")
    args = parser.parse_args(argv)
    try:
        table = timing_table(args.out)
    except (OSError, ValueError) as err:
        print(f"timing: {err}", file=sys.stderr)
        return 2
    if not args.no_write:
        write_timing(table, args.out)
    print(format_markdown(table) if args.markdown else format_timing(table))
    return 0
