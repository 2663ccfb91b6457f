"""The queue: every job of the graph settled, each as soon as what it waits for is done.

A job is *ready* once the jobs it waits for are done; ready jobs go to the executor in plan
order (a bandwidth search's grid points first: their run waits for all of them) whenever a
worker is free. Before a ready job is submitted, its config is composed here and it is
looked up (:class:`Preparer`): a run already finished under its fingerprint, or a grid
point already measured, is settled at once as *reused* and costs nothing; a run whose
fingerprint another job of this graph computes (the same config under two names: Table I's
sigma 200 is Fig. 3's SHIV run) waits for that job and takes a copy of its finished run,
so identical work is done once. A failed job fails every job that waits for it
(``skipped``); the others go on.
"""

from __future__ import annotations

import heapq
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shiv.app.run_identity import finished_results, mark_reused
from shiv.experiments.pipeline.jobs import GRID, Graph, Job

#: How long the queue waits for an outcome before it looks at its workers again (seconds).
POLL_S = 1.0


@dataclass
class Settled:
    """How a job ended: ``status`` (``done``, ``reused``, ``failed``, ``skipped``), its run
    directory, and the executor's outcome (worker, start, end, error) when it ran."""

    job: Job
    status: str
    run_dir: Path | None = None
    outcome: dict[str, Any] = field(default_factory=dict)


@dataclass
class Prepared:
    """What to do with a ready job: ``run`` it (its ``payload``), take it as ``reused``, or
    wait for the job computing the same ``fingerprint``."""

    action: str
    run_dir: Path | None = None
    fingerprint: str = ""
    payload: dict[str, Any] = field(default_factory=dict)


class Preparer:
    """Composes a ready job in this process (Hydra's compose API, as its worker will) and
    decides: run it, or take its finished run."""

    def __init__(self) -> None:
        self._configs: dict[tuple[str, ...], Any] = {}

    def compose(self, job: Job) -> Any:
        from shiv.experiments.pipeline.job_configs import JobConfigs

        if job.overrides not in self._configs:
            self._configs[job.overrides] = JobConfigs(list(job.overrides))
        return self._configs[job.overrides](job.params)

    def __call__(self, job: Job) -> Prepared:
        from shiv.experiments.pipeline.job_configs import fingerprint_of, run_dir_of

        cfg = self.compose(job)
        run_dir = run_dir_of(Path(job.sweep_dir), cfg)
        payload = {
            "job": job.id,
            "overrides": list(job.overrides),
            "params": dict(job.params),
            "sweep_dir": job.sweep_dir,
            "point": list(job.point),
        }
        if job.kind == GRID:
            from omegaconf import open_dict

            from shiv.app.tune import grid_point_done

            with open_dict(cfg):
                del cfg["hydra"]
            done = grid_point_done(cfg, *job.point)
            return Prepared("reused" if done else "run", run_dir, payload=payload)
        fingerprint = fingerprint_of(cfg)
        if finished_results(run_dir, fingerprint) is not None:
            mark_reused(run_dir, fingerprint)  # as the run itself would, found finished
            return Prepared("reused", run_dir, fingerprint)
        return Prepared("run", run_dir, fingerprint, payload)


def copy_finished_run(source: Path, target: Path, fingerprint: str) -> bool:
    """Give ``target`` a copy of the finished run in ``source`` (the same fingerprint: the
    same results); False if ``source`` holds no such run."""
    if finished_results(source, fingerprint) is None:
        return False
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("*.lock", ".reused"))
    mark_reused(target, fingerprint)
    return True


class RunQueue:
    """Settle every job of ``graph`` on ``executor``; ``on_settled`` hears of each job as it
    settles (records, progress, aggregation)."""

    def __init__(
        self,
        graph: Graph,
        executor: Any,
        on_settled: Callable[[Settled], None],
        prepare: Callable[[Job], Prepared] | None = None,
    ) -> None:
        self.graph = graph
        self.executor = executor
        self.on_settled = on_settled
        self.prepare = prepare or Preparer()
        self.order = {job.id: i for i, job in enumerate(graph.jobs)}
        self.jobs = graph.by_id
        self.waiting = {job.id: set(job.after) for job in graph.jobs}
        self.ready: list[tuple[int, int, str]] = []
        self.running: dict[str, Prepared] = {}
        self.status: dict[str, str] = {}
        #: fingerprint -> the job computing it; and the jobs waiting for that job's copy.
        self.computing: dict[str, str] = {}
        self.copies: dict[str, list[tuple[str, Prepared]]] = {}
        self.running_dirs: dict[str, Path] = {}
        for job in graph.jobs:
            if not job.after:
                self._make_ready(job.id)

    def _make_ready(self, job_id: str) -> None:
        first = 0 if self.jobs[job_id].kind == GRID else 1
        heapq.heappush(self.ready, (first, self.order[job_id], job_id))

    def run(self) -> dict[str, str]:
        """Settle every job; each job's status."""
        while len(self.status) < len(self.jobs):
            self._dispatch()
            if not self.running:
                if not self.ready and len(self.status) < len(self.jobs):
                    raise RuntimeError("jobs wait for each other in a circle: nothing can run")
                continue
            outcome = self.executor.next_outcome(POLL_S)
            if outcome is not None:
                self._ran(outcome)
        return self.status

    def _dispatch(self) -> None:
        while self.ready and self.executor.free > 0:
            _, _, job_id = heapq.heappop(self.ready)
            job = self.jobs[job_id]
            try:
                prepared = self.prepare(job)
            except Exception as err:  # noqa: BLE001 - a job that cannot be composed fails
                self._settle(Settled(job, "failed", outcome={"error": f"{err}"}))
                continue
            if prepared.action == "reused":
                self._settle(Settled(job, "reused", prepared.run_dir))
                continue
            owner = self.computing.get(prepared.fingerprint) if prepared.fingerprint else None
            if owner is not None and owner not in self.status:
                self.copies.setdefault(owner, []).append((job_id, prepared))
                continue
            done = owner is not None and self.status[owner] == "done"
            if done and self._copy(owner, job_id, prepared):
                continue
            if prepared.fingerprint:
                self.computing[prepared.fingerprint] = job_id
            self.running[job_id] = prepared
            self.executor.submit(prepared.payload)

    def _ran(self, outcome: dict[str, Any]) -> None:
        job_id = outcome["job"]
        prepared = self.running.pop(job_id)
        status = "done" if outcome.get("status") == "done" else "failed"
        if prepared.run_dir is not None:
            self.running_dirs[job_id] = prepared.run_dir
        self._settle(Settled(self.jobs[job_id], status, prepared.run_dir, outcome))
        for waiter, copy in self.copies.pop(job_id, []):
            if status == "done" and self._copy(job_id, waiter, copy):
                continue
            self.running[waiter] = copy
            self.executor.submit(copy.payload)

    def _copy(self, owner: str, job_id: str, prepared: Prepared) -> bool:
        """Settle ``job_id`` as reused with a copy of ``owner``'s finished run (its same
        fingerprint); False if there is none to copy."""
        source = self.running_dirs.get(owner)
        if source is None or prepared.run_dir is None:
            return False
        if not copy_finished_run(source, prepared.run_dir, prepared.fingerprint):
            return False
        self._settle(Settled(self.jobs[job_id], "reused", prepared.run_dir))
        return True

    def _settle(self, settled: Settled) -> None:
        job_id = settled.job.id
        self.status[job_id] = settled.status
        self.on_settled(settled)
        for dependent in self.graph.dependents.get(job_id, []):
            if dependent in self.status:
                continue
            if settled.status in ("failed", "skipped"):
                why = f"{job_id} did not finish"
                self._settle(Settled(self.jobs[dependent], "skipped", outcome={"error": why}))
                continue
            self.waiting[dependent].discard(job_id)
            if not self.waiting[dependent]:
                self._make_ready(dependent)
