"""The stage log: one module writes and reads what each stage of a reproduction did.

Two records per reproduction, both in its ``logs`` folder:

- each stage's sweep log (:func:`stage_log`), the launcher's output appended under an
  attempt line per launch (:func:`attempt_header`), from which :func:`log_wall_seconds`
  reads an attempt's wall time back;
- ``stages.csv`` (:data:`STAGES_FILE`), a row per stage and invocation
  (:func:`stage_row`): its runs, its wall seconds and its exit code. A row is written open
  (no exit code) before a stage launches and closed when it ends; an attempt cut without a
  word (``kill -9``, a machine or session that stopped) leaves it open, and the next
  invocation closes it from the stage's log with exit code :data:`CUT`
  (:func:`earlier_stages`), so the time table (:mod:`shiv.experiments.pipeline.timing`)
  counts every attempt.
"""

from __future__ import annotations

import os
import re
import time
from datetime import datetime
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.pipeline.plan import SweepPlan

#: A reproduction's table of stages and attempts, in its ``logs`` folder.
STAGES_FILE = "stages.csv"
#: The line that opens each attempt of a stage in its sweep log.
_ATTEMPT = re.compile(r"^=== attempt started (\d{4}-\d\d-\d\d \d\d:\d\d:\d\d)", re.MULTILINE)
_STAMP = "%Y-%m-%d %H:%M:%S"


def stage_log(logs: Path, stage: str) -> Path:
    """A stage's sweep log in the reproduction's ``logs`` folder (``:`` is no file-name
    character everywhere, so ``ablation:x`` logs to ``ablation_x.log``)."""
    return logs / f"{stage.replace(':', '_')}.log"


def attempt_header() -> str:
    """The line a stage's log gets before each launch: when, and by which reproduction."""
    return f"=== attempt started {time.strftime(_STAMP)} (reproduction pid {os.getpid()})\n"


def log_wall_seconds(log: Path) -> float:
    """A stage's wall seconds from its sweep log: the last attempt's start to the log's
    last write (NaN without a start line)."""
    try:
        starts = _ATTEMPT.findall(log.read_text(errors="replace"))
    except OSError:
        return float("nan")
    if not starts:
        return float("nan")
    started = datetime.strptime(starts[-1], _STAMP).timestamp()
    return max(0.0, log.stat().st_mtime - started)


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


def recorded_stages(logs: Path) -> pd.DataFrame | None:
    """Every attempt of ``logs/stages.csv`` (None without one), as the reproduction wrote it."""
    path = logs / STAGES_FILE
    return pd.read_csv(path) if path.is_file() else None
