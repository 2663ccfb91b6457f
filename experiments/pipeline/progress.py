"""An overall progress display for a reproduction: runs finished / total, elapsed, remaining.

Launchers (joblib, Ray, submitit) run jobs in processes or on machines we do not control, so
the display does not hook into them: a background thread counts the runs below the sweep
directories that this reproduction has finished, i.e. whose ``results.csv`` (written
atomically as a run's last step) is newer than the reproduction's start, or whose finished
results a run of this reproduction reused (it touches ``.reused`` beside them). A results
file left by an earlier reproduction does not count by itself: after a code or parameter
change it is stale and will be recomputed. The bar is a ``tqdm`` bar, which turns itself off
when stderr is not a terminal; the per-run bars are the runs' own.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from tqdm.auto import tqdm

from shiv.app.run_identity import REUSED_FILE
from shiv.experiments.io import find_results


def _finished_since(results: Path, since: float | None) -> bool:
    if since is None:
        return True
    reused = results.parent / REUSED_FILE
    times = [results.stat().st_mtime]
    if reused.is_file():
        times.append(reused.stat().st_mtime)
    return max(times) >= since


def count_finished(sweep_dirs: Sequence[tuple[Path, int]], since: float | None = None) -> int:
    """Runs below each directory finished (or reused) at or after ``since`` (a file-system
    time; None: every finished run), at most the directory's number of jobs, summed."""
    return sum(
        min(
            sum(_finished_since(p, since) for p in find_results(d, finished_only=True))
            if d.is_dir()
            else 0,
            n,
        )
        for d, n in sweep_dirs
    )


class SweepProgress:
    """A context manager that shows runs done / total while sweeps run.

    ``sweep_dirs`` pairs every sweep directory with its number of jobs. ``since`` (a
    file-system time, e.g. the modification time of a file written at the start) makes only
    runs finished or reused from then on count; None counts every finished run found. In a
    resumed reproduction the reused runs are counted as their jobs find them (a second or so
    each), so the estimate of the time remaining is low at first and settles as real runs
    finish.
    """

    def __init__(
        self,
        sweep_dirs: Sequence[tuple[Path, int]],
        description: str = "runs",
        interval_s: float = 1.0,
        disable: bool | None = None,
        since: float | None = None,
        log_every_s: float = 30.0,
    ) -> None:
        self.sweep_dirs = [(Path(d), int(n)) for d, n in sweep_dirs]
        self.since = since
        self.description = description
        self.interval_s = interval_s
        self.disable = disable
        self.total = sum(n for _, n in self.sweep_dirs)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar: tqdm | None = None
        self.log_every_s = log_every_s
        self._stage = ""
        self._started = time.monotonic()
        self._last_line = self._started

    def __enter__(self) -> SweepProgress:
        done = count_finished(self.sweep_dirs, self.since)
        self._bar = tqdm(
            total=self.total,
            initial=done,
            desc=self.description,
            unit="run",
            disable=self.disable,
            dynamic_ncols=True,
        )
        self._thread = threading.Thread(target=self._poll, name="sweep-progress", daemon=True)
        self._thread.start()
        return self

    def set_stage(self, text: str) -> None:
        """Show which sweep is running beside the bar."""
        self._stage = text
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=True)

    def write(self, text: str) -> None:
        """Print a line to stderr above the bar (plainly when the bar is off)."""
        tqdm.write(text, file=sys.stderr)

    def refresh(self) -> int:
        """Recount the finished runs now; return the count."""
        done = count_finished(self.sweep_dirs, self.since)
        if self._bar is not None and done != self._bar.n:
            self._bar.update(done - self._bar.n)
        return done

    def _poll(self) -> None:
        while not self._stop.wait(self.interval_s):
            done = self.refresh()
            if self._bar is not None and self._bar.disable and self.log_every_s > 0:
                self._log_line(done)

    def _log_line(self, done: int) -> None:
        """Without a terminal (no bar): a plain progress line every ``log_every_s`` seconds."""
        now = time.monotonic()
        if now - self._last_line < self.log_every_s:
            return
        self._last_line = now
        elapsed = now - self._started
        eta = f", about {elapsed / done * (self.total - done) / 60:.0f} min left" if done else ""
        stage = f" ({self._stage})" if self._stage else ""
        self.write(
            f"{self.description}: {done}/{self.total} runs finished{stage}, "
            f"{elapsed / 60:.1f} min elapsed{eta}"
        )

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.refresh()
        if self._bar is not None:
            self._bar.close()
