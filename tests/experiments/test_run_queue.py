"""The queue settles every job once what it waits for is done: in plan order (grid points
first) on the free workers, a failure skipping what waits for it, a finished run taken as it
is, and a run whose fingerprint another job computes copied from that job."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shiv.app.run_identity import write_manifest
from shiv.experiments.pipeline.jobs import GRID, Graph, Job
from shiv.experiments.pipeline.run_queue import Prepared, RunQueue


def job(name: str, after: tuple[str, ...] = (), kind: str = "main") -> Job:
    return Job(name, "stage", "fig5_needle", kind, "/s", (), {}, after)


class Executor:
    """Runs each submitted job at once (in order of submission) with ``workers`` slots;
    ``fail``: jobs whose run fails; ``write``: a finished run is written for each job."""

    def __init__(self, workers: int = 2, fail: tuple[str, ...] = (), runs: dict | None = None):
        self.workers, self.fail, self.runs = workers, set(fail), runs or {}
        self.queue: list[str] = []
        self.submitted: list[str] = []

    @property
    def free(self) -> int:
        return self.workers - len(self.queue)

    def submit(self, payload: dict) -> None:
        self.queue.append(payload["job"])
        self.submitted.append(payload["job"])

    def next_outcome(self, timeout: float) -> dict | None:
        if not self.queue:
            return None
        name = self.queue.pop(0)
        if name in self.runs:
            run_dir, fingerprint = self.runs[name]
            finish(run_dir, fingerprint)
        return {"job": name, "status": "failed" if name in self.fail else "done"}


def finish(run_dir: Path, fingerprint: str) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "results.csv").write_text(f"config_hash\n{fingerprint}\n")
    write_manifest(run_dir, fingerprint, 1, "iterations")


def prepare_all(reused: tuple[str, ...] = (), fingerprints: dict | None = None):
    fingerprints = fingerprints or {}

    def prepare(j: Job) -> Prepared:
        run_dir, fingerprint = fingerprints.get(j.id, (None, ""))
        if j.id in reused:
            return Prepared("reused", run_dir, fingerprint)
        return Prepared("run", run_dir, fingerprint, {"job": j.id})

    return prepare


def settle(graph: Graph, executor: Executor, prepare) -> tuple[dict, list[str]]:
    order: list[str] = []
    status = RunQueue(graph, executor, lambda s: order.append(s.job.id), prepare).run()
    return status, order


def test_a_job_runs_after_what_it_waits_for_and_grid_points_go_first():
    graph = Graph(
        [job("dagger"), job("shiv"), job("random", ("shiv",), "random"), job("g", kind=GRID)]
    )
    executor = Executor(workers=1)
    status, order = settle(graph, executor, prepare_all())
    assert set(status.values()) == {"done"}
    assert executor.submitted[0] == "g"
    assert order.index("random") > order.index("shiv")


def test_a_failure_skips_what_waits_for_it_and_the_rest_goes_on():
    graph = Graph([job("shiv"), job("random", ("shiv",), "random"), job("dagger")])
    status, _ = settle(graph, Executor(fail=("shiv",)), prepare_all())
    assert status == {"shiv": "failed", "random": "skipped", "dagger": "done"}


def test_a_finished_run_is_taken_as_it_is_and_never_submitted():
    graph = Graph([job("shiv"), job("random", ("shiv",), "random")])
    executor = Executor()
    status, _ = settle(graph, executor, prepare_all(reused=("shiv",)))
    assert status == {"shiv": "reused", "random": "done"}
    assert executor.submitted == ["random"]


@pytest.mark.parametrize("workers", [1, 2])
def test_one_run_of_a_fingerprint_the_other_job_gets_a_copy(tmp_path, workers):
    fig3, table1 = tmp_path / "fig3" / "shiv" / "seed0", tmp_path / "table1" / "sigma200" / "seed0"
    graph = Graph([job("fig3"), job("table1")])
    executor = Executor(workers=workers, runs={"fig3": (fig3, "same")})
    prepare = prepare_all(fingerprints={"fig3": (fig3, "same"), "table1": (table1, "same")})
    status, _ = settle(graph, executor, prepare)
    assert status == {"fig3": "done", "table1": "reused"}
    assert executor.submitted == ["fig3"]
    assert (table1 / "results.csv").read_bytes() == (fig3 / "results.csv").read_bytes()
    assert json.loads((table1 / "manifest.json").read_text())["config_hash"] == "same"


def test_jobs_waiting_for_each_other_in_a_circle_are_refused():
    with pytest.raises(RuntimeError, match="circle"):
        settle(Graph([job("a", ("b",)), job("b", ("a",))]), Executor(), prepare_all())
