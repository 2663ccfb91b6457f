"""Where a reproduction's jobs run: a local pool of worker processes, or Ray tasks.

Both take a job's payload (:func:`shiv.experiments.pipeline.worker.run_payload` runs it)
and give back its outcome; the queue (:mod:`shiv.experiments.pipeline.run_queue`) submits a
job only when what it waits for is done and a worker is free, so neither executor needs to
know the graph.

- :class:`Pool` (the default): ``workers`` processes started once, each running one job
  after another, so Python's, scikit-learn's and Hydra's start-up is paid once a worker,
  not once a run. Every worker asks the kernel to kill it when the reproduction dies,
  however it dies (``kill -9`` too), and ignores Ctrl-C, which the reproduction handles by
  stopping them; a worker that dies under a job (out of memory, say) fails that job and is
  replaced.
- :class:`RayPool`: each job a Ray task (``num_cpus=1``) on the cluster ``RAY_ADDRESS``
  names, or on a local Ray instance; Ray's scheduler places the tasks and reuses its worker
  processes. The run directories must be on a file system every node sees.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import queue
import signal
import sys
from collections.abc import Callable
from typing import Any

from shiv.experiments.pipeline.worker import THREAD_VARIABLES, run_payload

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In a worker: SIGKILL when the reproduction's process ends, however it ends; and if it
    ended before this call, exit now."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() == 1:
        os._exit(1)


def _worker_loop(tasks: Any, results: Any) -> None:
    """A pool worker: run each payload from ``tasks``, report to ``results``; None stops it."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while (payload := tasks.get()) is not None:
        results.put(("started", payload["job"], os.getpid()))
        results.put(("outcome", run_payload(payload), os.getpid()))


class Pool:
    """``workers`` local worker processes fed one job at a time."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError(f"workers={workers} is not allowed: at least one")
        self.workers = workers
        for variable in THREAD_VARIABLES:  # inherited by the workers (spawned below)
            os.environ.setdefault(variable, "1")
        self._context = multiprocessing.get_context("spawn")
        self._tasks = self._context.Queue()
        self._results = self._context.Queue()
        self._processes: dict[int, Any] = {}
        self._busy: dict[int, str] = {}  # pid -> job
        self._submitted: dict[str, dict[str, Any]] = {}  # job -> payload, until started
        for _ in range(workers):
            self._start_worker()

    def _start_worker(self) -> None:
        process = self._context.Process(
            target=_worker_loop, args=(self._tasks, self._results), daemon=True
        )
        process.start()
        self._processes[process.pid] = process

    @property
    def free(self) -> int:
        """How many more jobs may be submitted now: one running and one waiting a worker, so
        a worker that ends a job starts the next at once, while this process prepares."""
        return 2 * self.workers - len(self._submitted) - len(self._busy)

    def submit(self, payload: dict[str, Any]) -> None:
        self._submitted[payload["job"]] = payload
        self._tasks.put(payload)

    def next_outcome(self, timeout: float) -> dict[str, Any] | None:
        """The next finished job's outcome, or None after ``timeout`` seconds."""
        try:
            kind, value, pid = self._results.get(timeout=timeout)
        except queue.Empty:
            return self._check_workers()
        if kind == "started":
            self._submitted.pop(value, None)
            self._busy[pid] = value
            return None
        self._busy.pop(pid, None)
        return value

    def _check_workers(self) -> dict[str, Any] | None:
        """A worker that died under a job: replaced, and that job failed."""
        for pid, process in list(self._processes.items()):
            if process.is_alive():
                continue
            del self._processes[pid]
            self._start_worker()
            if (job := self._busy.pop(pid, None)) is not None:
                code = process.exitcode
                return {
                    "job": job,
                    "status": "failed",
                    "error": f"its worker (pid {pid}) died with exit code {code}",
                    "worker": str(pid),
                }
        return None

    def close(self, kill: bool = False) -> None:
        """Stop the workers: at once with ``kill``, else after their current job."""
        if kill:
            for process in self._processes.values():
                process.kill()
        else:
            for _ in self._processes:
                self._tasks.put(None)
        for process in self._processes.values():
            process.join(timeout=None if not kill else 5)
        self._tasks.close()
        self._results.close()


class RayPool:
    """Jobs as Ray tasks, on the cluster at ``address`` (None: ``RAY_ADDRESS``, else a local
    Ray instance started here)."""

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        import ray

        self._ray = ray
        os.environ.setdefault("RAY_AUTH_MODE", "disabled")
        address = address or os.environ.get("RAY_ADDRESS") or None
        if not ray.is_initialized():
            ray.init(address=address, num_cpus=workers if address is None else None)
        self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote: Callable[..., Any] = ray.remote(num_cpus=1, max_retries=0)(run_payload)
        self._refs: dict[Any, str] = {}

    @property
    def free(self) -> int:
        return self.workers - len(self._refs)

    def submit(self, payload: dict[str, Any]) -> None:
        self._refs[self._remote.remote(payload)] = payload["job"]

    def next_outcome(self, timeout: float) -> dict[str, Any] | None:
        if not self._refs:
            return None
        ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
        if not ready:
            return None
        job = self._refs.pop(ready[0])
        try:
            return self._ray.get(ready[0])
        except Exception as err:  # noqa: BLE001 - a task that Ray could not run is failed
            return {"job": job, "status": "failed", "error": f"{type(err).__name__}: {err}"}

    def close(self, kill: bool = False) -> None:
        for ref in list(self._refs):
            self._ray.cancel(ref, force=True)
        self._refs.clear()
        self._ray.shutdown()


#: The executors ``--launcher`` names.
LAUNCHERS = ("pool", "ray")


def executor(launcher: str, workers: int) -> Pool | RayPool:
    """The executor ``launcher`` names, with ``workers`` workers (Ray: None for the
    cluster's CPUs when it is a remote one)."""
    if launcher == "pool":
        return Pool(workers)
    if launcher == "ray":
        return RayPool(workers=workers)
    raise ValueError(f"launcher={launcher!r} is not allowed: one of {LAUNCHERS}")
