"""What a reproduction did, written and read in one place: its jobs and its attempts.

Two tables in the reproduction's ``logs`` folder:

- ``jobs.csv`` (:data:`JOBS_FILE`), a row per job an invocation settled: the job's id, its
  artifact, kind and run directory, the jobs it waited for (``after``), the worker that ran
  it, its start and end (seconds since that invocation started), the run's own seconds
  (``run_s``: what its log says on finishing), whether it was found finished (``reused``)
  and its status (``done``, ``reused``, ``failed``, ``skipped``). A resumed reproduction
  appends its own rows, so every attempt's work is counted.
- ``attempts.csv`` (:data:`ATTEMPTS_FILE`), a row per invocation: when it started (on the
  clock of the file system the runs write to), its wall seconds and its exit code. A row is
  written open (no exit code) when an invocation starts and closed when it ends; one cut
  without a word (``kill -9``, a machine or session that stopped) stays open, and the next
  invocation closes it with exit code :data:`CUT` and the wall time to its last settled job
  (:func:`close_cut_attempts`), so the time table (:mod:`shiv.experiments.pipeline.timing`)
  counts it.
"""

from __future__ import annotations

import re
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic

JOBS_FILE = "jobs.csv"
ATTEMPTS_FILE = "attempts.csv"
#: ``exit_code`` of an attempt whose process ended without recording its end.
CUT = -9
#: A run's log (``shiv-run.log``, written by the run itself) and its line on finishing.
RUN_LOG = "shiv-run.log"
_FINISHED = re.compile(r"run finished in ([0-9.]+) s")


@dataclass(frozen=True)
class JobRecord:
    """One row of ``jobs.csv``."""

    attempt: int
    job: str
    stage: str
    artifact: str
    kind: str
    run_dir: str
    after: str
    worker: str
    start_s: float
    end_s: float
    run_s: float
    reused: bool
    status: str


JOB_COLUMNS = list(JobRecord.__dataclass_fields__)
ATTEMPT_COLUMNS = ["attempt", "started", "wall_s", "exit_code", "scope", "scale", "workers"]


def logged_run_seconds(run_dir: Path) -> float:
    """The seconds a run's own log gives (its last ``run finished in <s> s`` line), NaN
    without one."""
    try:
        found = _FINISHED.findall((Path(run_dir) / RUN_LOG).read_text(errors="replace"))
    except OSError:
        return float("nan")
    return float(found[-1]) if found else float("nan")


class Records:
    """The job and attempt tables of the reproduction whose logs are in ``logs``."""

    def __init__(self, logs: Path) -> None:
        self.logs = Path(logs)
        self.jobs_path = self.logs / JOBS_FILE
        self.attempts_path = self.logs / ATTEMPTS_FILE
        self.jobs: list[dict] = self._read(self.jobs_path)
        self.attempts: list[dict] = self._read(self.attempts_path)
        self.attempt = 0
        self.started = 0.0

    @staticmethod
    def _read(path: Path) -> list[dict]:
        try:
            return pd.read_csv(path, keep_default_na=False, na_values=[""]).to_dict("records")
        except (OSError, ValueError):
            return []

    def close_cut_attempts(self) -> None:
        """Close every attempt an earlier invocation left open: exit code :data:`CUT`, its
        wall time to the end of its last settled job (0 if it settled none)."""
        for row in self.attempts:
            if pd.isna(row.get("exit_code")):
                ends = [j["end_s"] for j in self.jobs if j["attempt"] == row["attempt"]]
                row["wall_s"] = round(max(ends), 3) if ends else 0.0
                row["exit_code"] = CUT

    def open_attempt(self, started: float, scope: str, scale: str, workers: int) -> None:
        """Record this invocation's start (``started``: a file-system time stamp)."""
        self.close_cut_attempts()
        self.attempt = 1 + max((int(r["attempt"]) for r in self.attempts), default=0)
        self.started = started
        self.attempts.append(
            {
                "attempt": self.attempt,
                "started": started,
                "wall_s": float("nan"),
                "exit_code": float("nan"),
                "scope": scope,
                "scale": scale,
                "workers": workers,
            }
        )
        self._write_attempts()

    def close_attempt(self, wall_s: float, exit_code: int) -> None:
        """Record this invocation's end."""
        for row in self.attempts:
            if row["attempt"] == self.attempt:
                row["wall_s"] = round(wall_s, 3)
                row["exit_code"] = exit_code
        self._write_attempts()

    def add_job(self, record: JobRecord) -> None:
        """Append a settled job (written at once, so a cut invocation keeps it)."""
        self.jobs.append(asdict(record))
        write_csv_atomic(pd.DataFrame(self.jobs, columns=JOB_COLUMNS), self.jobs_path)

    def since_start(self) -> float:
        """Seconds since this invocation started, on the same clock as its start stamp."""
        return max(0.0, time.time() - self.started)

    def _write_attempts(self) -> None:
        frame = pd.DataFrame(self.attempts, columns=ATTEMPT_COLUMNS)
        frame["exit_code"] = frame["exit_code"].astype("Int64")
        write_csv_atomic(frame, self.attempts_path)


def read_jobs(logs: Path) -> pd.DataFrame:
    """``jobs.csv`` of a reproduction (an empty frame with its columns if there is none)."""
    try:
        return pd.read_csv(Path(logs) / JOBS_FILE)
    except (OSError, ValueError):
        return pd.DataFrame(columns=JOB_COLUMNS)


def read_attempts(logs: Path) -> pd.DataFrame:
    """``attempts.csv`` of a reproduction, cut attempts closed as the next invocation would."""
    records = Records(Path(logs))
    records.close_cut_attempts()
    return pd.DataFrame(records.attempts, columns=ATTEMPT_COLUMNS)
