"""One failed job never sinks a sweep: it is recorded with its one-line error, the others
finish, and the sweep exits non-zero naming the failed jobs.

Hydra 1.3's launchers (basic, joblib, Ray, submitit) catch a job's exception and carry on
with the batch, but the sweeper then re-raises the first one: the sweep ends in a traceback,
its ``on_multirun_end`` callbacks (the sweep summary, an artifact's aggregation) never run,
and which other jobs failed is lost. So in a multirun ``shiv-run``'s task catches its own
error (:func:`record_failure`): one log line, the error with its traceback in the job's
folder (:data:`JOB_ERROR_FILE`), and a NaN return value, whatever process the launcher ran it
in. :class:`FailedJobs`, in the launching process, collects those files when the sweep ends
(after every other callback), writes :data:`FAILED_JOBS_FILE` into the sweep directory and
prints one line per failed job; ``shiv-run`` then exits with :data:`SWEEP_FAILED`.

A refused config (exit 2) still stops the sweep at once: it is the command's mistake, not one
job's.
"""

from __future__ import annotations

import csv
import io
import logging
import traceback
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)

#: A failed job's error (first line) and traceback, in its own folder.
JOB_ERROR_FILE = "job_error.txt"
#: The sweep's failed jobs (folder, overrides, error), in the sweep directory.
FAILED_JOBS_FILE = "failed_jobs.csv"
#: ``shiv-run``'s exit status when some jobs of a sweep failed.
SWEEP_FAILED = 1

#: The failed jobs of the last sweep this process launched: (folder, overrides, error).
failed: list[tuple[str, str, str]] = []
#: Where that sweep's list of them is (:data:`FAILED_JOBS_FILE`).
failed_list: list[Path] = []


def one_line(err: BaseException) -> str:
    """The error as one line: ``shiv-run``'s own sentence for a folder that cannot be made or
    written, else the type and first line of the error itself (for an error Hydra wraps, e.g.
    an environment's constructor that raised, the one it wraps)."""
    from hydra.errors import HydraException

    from shiv.app.cli_errors import unwritable_folder

    if (line := unwritable_folder(err)) is not None:
        return line
    while isinstance(err, HydraException) and err.__cause__ is not None:
        err = err.__cause__
    text = next((t.strip() for t in str(err).splitlines() if t.strip()), "")
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def clear_failure(job_dir: str | Path) -> None:
    """Forget an earlier attempt's failure of the job in ``job_dir`` (it runs again)."""
    (Path(job_dir) / JOB_ERROR_FILE).unlink(missing_ok=True)


def record_failure(job_dir: str | Path, overrides: list[str], err: BaseException) -> bool:
    """Write ``err`` (one line, the job's overrides, the traceback) to the job's folder and
    log it in one line; False if the file could not be written."""
    line = one_line(err)
    log.error("job %s failed: %s", " ".join(overrides), line)
    trace = "".join(traceback.format_exception(type(err), err, err.__traceback__))
    try:
        from shiv.atomic import write_text_atomic

        folder = Path(job_dir)
        folder.mkdir(parents=True, exist_ok=True)
        write_text_atomic(f"{line}\n{' '.join(overrides)}\n\n{trace}", folder / JOB_ERROR_FILE)
    except OSError as write_error:
        log.error("the failure could not be recorded in %s: %s", job_dir, write_error)
        return False
    return True


def read_failures(sweep_dir: str | Path) -> list[tuple[str, str, str]]:
    """(job folder, overrides, error) of every failed job recorded below ``sweep_dir``."""
    rows = []
    for path in sorted(Path(sweep_dir).rglob(JOB_ERROR_FILE)):
        try:
            line, overrides, *_ = path.read_text().split("\n", 2)
        except (OSError, ValueError):
            continue
        rows.append((str(path.parent), overrides, line))
    return rows


class FailedJobs(Callback):
    """Clears a sweep directory's old failure records when the sweep starts; when it ends
    (after the other callbacks), lists the jobs that failed (:func:`read_failures`) in
    :data:`FAILED_JOBS_FILE` and one line each, for ``shiv-run`` to exit non-zero."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        failed.clear()
        try:
            sweep_dir = Path(str(config.hydra.sweep.dir))
        except Exception:  # an unresolvable directory is Hydra's to report
            return
        if sweep_dir.is_dir():
            for path in sweep_dir.rglob(JOB_ERROR_FILE):
                path.unlink(missing_ok=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        failed[:] = read_failures(sweep_dir)
        if not failed:
            return
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(["job_dir", "overrides", "error"])
        writer.writerows(failed)
        from shiv.atomic import write_text_atomic

        failed_list[:] = [write_text_atomic(buffer.getvalue(), sweep_dir / FAILED_JOBS_FILE)]


def failed_lines() -> list[str]:
    """What ``shiv-run`` prints after a sweep with failed jobs: one line per job (its
    overrides, its error, where the traceback is) and a last one (none: none failed)."""
    if not failed:
        return []
    lines = [
        f"job {overrides} failed: {line} (traceback: {Path(folder) / JOB_ERROR_FILE})"
        for folder, overrides, line in failed
    ]
    noun = "job" if len(failed) == 1 else "jobs"
    listed = f" (listed in {failed_list[0]})" if failed_list else ""
    return [*lines, f"{len(failed)} {noun} of the sweep failed, the others finished{listed}"]
