"""``benchmarks/reproduction_model.py``: list scheduling of a reproduction's jobs on W workers,
checked on hand-made graphs whose schedules are worked out by hand, and the two ways it reads
a finished reproduction (the pipeline's ``jobs.csv``, or its run directories)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def model():
    path = ROOT / "benchmarks" / "reproduction_model.py"
    spec = importlib.util.spec_from_file_location("reproduction_model", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


# A 3 s, B 2 s, C 1 s after A, D 4 s, E 2 s after B and C; the plan lists A, B, C, D, E.
SECONDS = [3.0, 2.0, 1.0, 4.0, 2.0]
AFTER = [[], [], [0], [], [1, 2]]


def test_two_workers_start_the_first_ready_job_in_plan_order(model):
    # t=0: A on worker 0, B on 1 (D ready but no worker). t=2: B ends, C still waits for A,
    # so D starts on 1. t=3: A ends, C on 0. t=4: C ends, E (B and C done) on 0. Both end at 6.
    schedule = model.list_schedule(SECONDS, AFTER, 2)
    assert schedule.start == [0.0, 0.0, 3.0, 2.0, 4.0]
    assert schedule.end == [3.0, 2.0, 4.0, 6.0, 6.0]
    assert schedule.worker == [0, 1, 0, 1, 0]
    assert schedule.makespan == 6.0


def test_one_worker_runs_the_ready_jobs_in_plan_order_and_many_reach_the_critical_path(model):
    # One worker: A, then (B, C, D ready) B, C, D, E: the sum, 12 s.
    one = model.list_schedule(SECONDS, AFTER, 1)
    assert one.start == [0.0, 3.0, 5.0, 6.0, 10.0] and one.makespan == 12.0
    # Enough workers: the longest chain, A -> C -> E = 6 s.
    assert model.list_schedule(SECONDS, AFTER, 5).makespan == 6.0
    assert model.critical_path(SECONDS, AFTER) == 6.0


def test_jobs_that_end_together_all_end_before_the_next_starts(model):
    # P and Q end at 2 together; R (after both) comes before S in the plan, so R takes the
    # first free worker, whichever of P and Q was popped first.
    schedule = model.list_schedule([2.0, 2.0, 1.0, 1.0], [[], [], [0, 1], []], 2)
    assert schedule.start == [0.0, 0.0, 2.0, 2.0]
    assert schedule.worker == [0, 1, 0, 1]


@pytest.mark.parametrize(
    ("seconds", "after", "message"),
    [
        ([1.0, 1.0], [[1], [0]], "cycle"),
        ([1.0], [[3]], "not another job"),
        ([1.0, math.nan], [[], []], "finite"),
    ],
)
def test_a_cycle_an_unknown_job_or_unknown_seconds_is_refused(model, seconds, after, message):
    with pytest.raises(ValueError, match=message):
        model.list_schedule(seconds, after, 2)


def test_jobs_csv_gives_the_graph_the_seconds_and_the_measured_wall(model, tmp_path):
    (tmp_path / "logs").mkdir()
    rows = [
        # job, kind, after, worker, start, end, run_s, reused
        ("a", "main", "", "w1", 1.0, 4.0, 2.5, False),
        ("b", "main", "", "w2", 1.0, 3.0, 1.5, False),
        ("r", "random", "a", "w2", 4.5, 5.5, 0.5, False),
        ("s", "random", "b", "w1", 4.2, 4.3, 0.1, True),
    ]
    frame = pd.DataFrame(
        rows, columns=["job", "kind", "after", "worker", "start_s", "end_s", "run_s", "reused"]
    ).assign(attempt=1, artifact="fig", run_dir="x")
    frame.to_csv(tmp_path / "logs" / "jobs.csv", index=False)
    jobs = model.load_jobs(tmp_path)
    assert jobs.ids == ["a", "b", "r", "s"]
    assert jobs.after == [[], [], [0], [1]]
    assert jobs.seconds == pytest.approx([3.0, 2.0, 1.0, 0.1])
    assert jobs.makespan_s == pytest.approx(4.5) and jobs.workers_measured == 2
    # worker 1: a ends 4.0, s starts 4.2; worker 2: b ends 3.0, r starts 4.5
    assert jobs.gap_s == pytest.approx((0.2 + 1.5) / 2)
    assert model.load_jobs(tmp_path, "run").seconds == pytest.approx([2.5, 1.5, 0.5, 0.1])
    table = model.predictions(jobs, [2])
    assert table["wall_s"].iloc[0] == pytest.approx(4.0)  # a 0-3, b 0-2, r 3-4, s 2-2.1
    assert "predicted / measured" in model.report(jobs, table, tmp_path)


def test_without_jobs_csv_a_random_control_waits_for_its_shiv_run(model, tmp_path):
    sweep = tmp_path / "sweeps" / "quick" / "fig3_driving"
    for name, seconds in (("dagger/seed0", 3.0), ("shiv/seed0", 5.0), ("random/seed0", 2.0)):
        run = sweep / name
        run.mkdir(parents=True)
        (run / "manifest.json").write_text(json.dumps({"config_hash": "x"}))
        (run / "shiv-run.log").write_text(f"... run finished in {seconds} s; results in {run}\n")
    jobs = model.load_jobs(tmp_path)
    names = [Path(j).relative_to(sweep).as_posix() for j in jobs.ids]
    assert names == ["dagger/seed0", "shiv/seed0", "random/seed0"]
    assert jobs.seconds == [3.0, 5.0, 2.0]
    assert jobs.after == [[], [], [1]]
    assert model.predictions(jobs, [2])["wall_s"].iloc[0] == pytest.approx(7.0)
