"""A resumed reproduction runs no job whose run is finished under its very fingerprint, and
runs one that has a run to do (a missing manifest, another config)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from hydra import initialize_config_module

from shiv.app.config import register_configs
from shiv.app.run_identity import MANIFEST_FILE, REUSED_FILE
from shiv.experiments.pipeline.driver import cache_override, main
from shiv.experiments.pipeline.job_configs import job_overrides
from shiv.experiments.pipeline.jobs import build_graph
from shiv.experiments.pipeline.plan import plan_all
from shiv.experiments.pipeline.records import read_jobs
from shiv.experiments.pipeline.run_queue import Preparer

ARGS = ["--scope", "paper", "--scale", "quick", "--only", "fig5_needle", "--seeds", "1"]


def plans(out: Path, extra: tuple[str, ...] = ()):
    return plan_all(
        ["fig5_needle"], "quick", out / "sweeps", 1, [cache_override(out), *extra], False
    )


def prepared(out: Path, extra: tuple[str, ...] = ()) -> dict[str, object]:
    """Each job of Fig. 5's graph, as the queue would prepare it now."""
    register_configs()
    graph = build_graph(plans(out, extra), {})
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        preparer = Preparer()
        return {job.id: preparer(job) for job in graph.jobs}


def last_attempt(out: Path) -> pd.DataFrame:
    jobs = read_jobs(out / "logs")
    return jobs[jobs["attempt"] == jobs["attempt"].max()]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory) -> Path:
    """Fig. 5 at quick scale on one seed: DAgger and SHIV, then SHIV's random control."""
    out = tmp_path_factory.mktemp("finished") / "out"
    assert main([*ARGS, "--out", str(out)]) == 0
    return out


def test_every_job_is_found_finished_where_its_run_wrote(reproduced):
    found = prepared(reproduced)
    assert len(found) == 3
    for job_id, p in found.items():
        assert p.action == "reused", job_id
        method = job_id.split("method=")[1].split(",")[0]
        assert p.run_dir == (plans(reproduced)[0].sweep_dir / method / "seed0").resolve()


def test_a_finished_reproduction_runs_nothing_again(reproduced):
    before = {p: p.read_bytes() for p in reproduced.glob("*.csv") if p.name != "timing.csv"}
    assert main([*ARGS, "--out", str(reproduced)]) == 0
    rows = last_attempt(reproduced)
    assert len(rows) == 3 and set(rows["status"]) == {"reused"}
    for run_dir in rows["run_dir"]:
        assert (Path(run_dir) / REUSED_FILE).is_file()
    after = {p: p.read_bytes() for p in reproduced.glob("*.csv") if p.name != "timing.csv"}
    assert after == before


def test_a_job_with_a_run_to_do_is_run(reproduced):
    run_dir = plans(reproduced)[0].sweep_dir / "random" / "seed0"
    (run_dir / MANIFEST_FILE).unlink()
    assert main([*ARGS, "--out", str(reproduced)]) == 0
    rows = last_attempt(reproduced).set_index("kind")
    assert rows.loc["random", "status"] == "done"
    assert set(rows.loc["main", "status"]) == {"reused"}
    assert (run_dir / MANIFEST_FILE).is_file()


def test_another_config_is_not_taken_for_the_finished_runs(reproduced):
    found = prepared(reproduced, ("domain.stop_cost=0.5",))
    assert all(p.action == "run" for job, p in found.items() if "+random" not in job)


def test_a_jobs_parameters_come_after_the_stages_overrides():
    overrides = ["sweep=fig5_needle", "scale=quick", "seed=1"]
    assert job_overrides(overrides, {"method": "shiv", "seed": "3"}) == [
        *overrides,
        "method=shiv",
        "seed=3",
    ]
