"""The reproduction's progress: jobs settled out of all, the time elapsed and left.

A ``tqdm`` bar over every job of the queue, moved as each job settles (run, reused, failed
or skipped), with what the workers are on beside it; tqdm turns itself off when stderr is no
terminal, and a plain line then says the same every ``log_every_s`` seconds. The time left
is estimated from the jobs this invocation ran, not the ones it found finished (a second
each at most), so a resumed reproduction's estimate is not thrown by its reused runs.
"""

from __future__ import annotations

import sys
import time

from tqdm.auto import tqdm


class Progress:
    """A context manager showing ``total`` jobs settling."""

    def __init__(
        self,
        total: int,
        description: str = "jobs",
        disable: bool | None = None,
        log_every_s: float = 30.0,
    ) -> None:
        self.total = total
        self.description = description
        self.disable = disable
        self.log_every_s = log_every_s
        self.settled = 0
        self.ran = 0
        self.ran_seconds = 0.0
        self.running: list[str] = []
        self._bar: tqdm | None = None
        self._started = time.monotonic()
        self._last_line = self._started

    def __enter__(self) -> Progress:
        self._bar = tqdm(
            total=self.total,
            desc=self.description,
            unit="job",
            disable=self.disable,
            dynamic_ncols=True,
        )
        return self

    def write(self, text: str) -> None:
        """A line to stderr above the bar (plainly when the bar is off)."""
        tqdm.write(text, file=sys.stderr)

    def settle(self, ran: bool, running: list[str]) -> None:
        """One more job settled (``ran``: by this invocation's workers); ``running``: what
        the workers are on now."""
        self.settled += 1
        self.ran += int(ran)
        self.running = running
        if self._bar is not None:
            self._bar.update(1)
            if running:
                self._bar.set_postfix_str(", ".join(sorted(set(running))), refresh=False)
        self.tick()

    def eta_s(self) -> float | None:
        """Seconds left, from the pace of the jobs this invocation ran (None before one)."""
        if not self.ran:
            return None
        elapsed = time.monotonic() - self._started
        return elapsed / self.ran * max(0, self.total - self.settled)

    def tick(self) -> None:
        """Without a terminal: a plain line every ``log_every_s`` seconds."""
        if self._bar is None or not self._bar.disable or self.log_every_s <= 0:
            return
        now = time.monotonic()
        if now - self._last_line < self.log_every_s:
            return
        self._last_line = now
        eta = self.eta_s()
        left = f", about {eta / 60:.0f} min left" if eta is not None else ""
        on = f" (running {', '.join(sorted(set(self.running)))})" if self.running else ""
        self.write(
            f"{self.description}: {self.settled}/{self.total} jobs settled{on}, "
            f"{(now - self._started) / 60:.1f} min elapsed{left}"
        )

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()
