"""Where a reproduction's time went (``python -m shiv.experiments.timing <out>``).

For every stage of a finished (or partly finished) reproduction in ``<out>`` (a paper
sweep, its random control, an ablation) and every artifact: the runs, their seconds
(``run_s``), the stage's wall seconds (``wall_s``), and the share of the runs' seconds spent
in roll-outs, the supervisor, policy fits, selector fits and scores, the audit and the
evaluation episodes (results.csv's ``time_*`` columns; ``other`` is the rest: D0, C_sup,
building the domain, pictures). A run's seconds are the ones its log records on finishing
(else its job directory's start, Hydra's ``.hydra`` record, to its manifest, written last):
one process's elapsed time, its
CPU time on one core when the machine is not oversubscribed (under load it includes the
waits for a core). The stages' wall seconds are ``logs/stages.csv`` (written by the
reproduction, a row per stage and invocation, so a resumed reproduction adds up every
attempt's time on a stage; an attempt cut without a word, by ``kill -9`` or the machine's end,
leaves its row open and the next invocation closes it from the stage's log, the attempt's start
line to the log's last write); an older reproduction without it gets them from its sweep logs
in the same way (the last attempt only). Writes ``<out>/timing.csv`` and prints the
table.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.pipeline.stages import log_wall_seconds, recorded_stages, stage_log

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
#: A run's log (``shiv.app.run``'s Hydra job log) and its line on finishing.
RUN_LOG = "shiv-run.log"
_FINISHED = re.compile(r"run finished in ([0-9.]+) s")


def logged_run_seconds(run_dir: Path) -> float:
    """The seconds the run's own log gives (its last ``run finished in <s> s`` line in
    ``shiv-run.log``), NaN without one."""
    try:
        found = _FINISHED.findall((run_dir / RUN_LOG).read_text(errors="replace"))
    except OSError:
        return float("nan")
    return float(found[-1]) if found else float("nan")


def run_seconds(run_dir: Path) -> float:
    """A finished run's seconds: what its log says, else its ``.hydra`` record (the job's
    start) to its manifest.

    The log comes first because a resumed sweep rewrites the ``.hydra`` record of every
    run it finds finished, which would make those runs take no time at all; a run resumed
    from a checkpoint counts its last attempt only.
    """
    if (seconds := logged_run_seconds(run_dir)) == seconds:
        return seconds
    start = run_dir / ".hydra" / "config.yaml"
    end = run_dir / "manifest.json"
    if not (start.is_file() and end.is_file()):
        return float("nan")
    return max(0.0, end.stat().st_mtime - start.stat().st_mtime)


def run_rows(sweep_dir: Path) -> pd.DataFrame:
    """One row per finished run below ``sweep_dir``: its method, seconds and phase sums."""
    rows = []
    for results in sorted(Path(sweep_dir).rglob("results.csv")):
        run_dir = results.parent
        if not (run_dir / "manifest.json").is_file():
            continue
        frame = pd.read_csv(results)
        method = str(frame["method"].iloc[0]) if "method" in frame and len(frame) else ""
        row = {"run_dir": str(run_dir), "method": method, "run_s": run_seconds(run_dir)}
        for phase in PHASES:
            column = f"time_{phase}_s"
            row[phase] = float(frame[column].sum()) if column in frame else 0.0
        rows.append(row)
    return pd.DataFrame(rows, columns=["run_dir", "method", "run_s", *PHASES])


#: Stages whose runs are a sweep directory's ``method=random`` runs (a random control shares
#: its directory with the sweep or ablation it is matched to), and the ablations' stages.
RANDOM_KINDS = ("random", "ablation_random")
ABLATION_KINDS = ("ablation", "ablation_random")


def stages_of(out: Path) -> pd.DataFrame:
    """The stages of the reproduction in ``out``: ``logs/stages.csv`` or, without it, the
    sweep directories below ``out/sweeps`` and their logs."""
    attempts = recorded_stages(out / "logs")
    if attempts is not None:
        stages = attempts.drop_duplicates("stage", keep="last").set_index("stage")
        stages["wall_s"] = attempts.groupby("stage")["wall_s"].sum()
        stages = stages.reset_index()
        stages.loc[stages["kind"].isin(ABLATION_KINDS), "artifact"] = "ablations"
        return stages[["stage", "artifact", "kind", "sweep_dir", "wall_s"]]
    rows = []
    for label in sorted(p for p in (out / "sweeps").glob("*") if p.is_dir()):
        for sweep_dir in sorted(p for p in label.iterdir() if p.is_dir()):
            if sweep_dir.name == "ablations":
                for ablation in sorted(p for p in sweep_dir.iterdir() if p.is_dir()):
                    name = f"ablation:{ablation.name}"
                    rows.append((name, "ablations", "ablation", ablation))
                    if (ablation / "random").is_dir():
                        rows.append((f"{name}+random", "ablations", "ablation_random", ablation))
                continue
            rows.append((sweep_dir.name, sweep_dir.name, "main", sweep_dir))
            if (sweep_dir / "random").is_dir():
                rows.append((f"{sweep_dir.name}+random", sweep_dir.name, "random", sweep_dir))
    frame = pd.DataFrame(rows, columns=["stage", "artifact", "kind", "sweep_dir"])
    frame["wall_s"] = [log_wall_seconds(stage_log(out / "logs", stage)) for stage in frame["stage"]]
    return frame


def _stage_runs(runs: pd.DataFrame, kind: str, shared_with_random: bool) -> pd.DataFrame:
    """The runs of a stage in its sweep directory: the random control's are the
    ``method=random`` runs of a sweep that has one, the main stage's the others."""
    if kind in RANDOM_KINDS:
        return runs[runs["method"] == "random"]
    if shared_with_random:
        return runs[runs["method"] != "random"]
    return runs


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


def timing_table(out: str | Path) -> pd.DataFrame:
    """The time table of the reproduction in ``out``: a row per stage, then a row per
    artifact over its stages (``stage`` = ``all``), then the whole (``artifact`` = ``all``)."""
    out = Path(out)
    stages = stages_of(out)
    if stages.empty:
        raise ValueError(f"{out} holds no sweep of a reproduction (no {out / 'sweeps'})")
    with_random = set(stages.loc[stages["kind"].isin(RANDOM_KINDS), "sweep_dir"].astype(str))
    cache: dict[str, pd.DataFrame] = {}
    rows, per_stage = [], []
    for stage in stages.itertuples(index=False):
        sweep_dir = str(stage.sweep_dir)
        if sweep_dir not in cache:
            cache[sweep_dir] = run_rows(Path(sweep_dir))
        runs = _stage_runs(cache[sweep_dir], stage.kind, sweep_dir in with_random)
        per_stage.append((stage.artifact, runs, float(stage.wall_s)))
        rows.append(_summary(stage.artifact, stage.stage, runs, float(stage.wall_s)))
    artifacts = list(dict.fromkeys(a for a, _, _ in per_stage))
    for artifact in artifacts:
        parts = [(r, w) for a, r, w in per_stage if a == artifact]
        if len(parts) > 1:
            runs = pd.concat([r for r, _ in parts], ignore_index=True)
            rows.append(_summary(artifact, "all", runs, sum(w for _, w in parts)))
    everything = pd.concat([r for _, r, _ in per_stage], ignore_index=True)
    rows.append(_summary("all", "all", everything, sum(w for _, _, w in per_stage)))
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
