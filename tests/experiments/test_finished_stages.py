"""A resumed reproduction does not launch a stage whose every run is finished, and launches
one that has a run to do (a missing manifest, another config)."""

from __future__ import annotations

from pathlib import Path

import pytest

from shiv.app.run_identity import MANIFEST_FILE, REUSED_FILE
from shiv.experiments.pipeline.driver import cache_override, main
from shiv.experiments.pipeline.finished_stages import finished_stage_runs, job_overrides
from shiv.experiments.pipeline.plan import plan_all

ARGS = ["--scale", "quick", "--only", "fig5_needle", "--seeds", "1", "--no-ablations"]
EXTRA = ["hydra.launcher.n_jobs=1"]


def attempts(out: Path, stage: str) -> int:
    """How many times ``stage`` was launched (its log's header lines)."""
    log = out / "logs" / f"{stage.replace(':', '_')}.log"
    return log.read_text().count("=== attempt started") if log.is_file() else 0


def run_dirs(plan) -> set[Path]:
    """Where Fig. 5's jobs write: ``<method>/seed<seed>`` below the sweep directory."""
    return {plan.sweep_dir / job["method"] / f"seed{job['seed']}" for job in plan.jobs}


def plans(out: Path, extra: list[str] = EXTRA):
    return plan_all(
        ["fig5_needle"], "quick", out / "sweeps", "joblib", 1, [cache_override(out), *extra], False
    )


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory) -> Path:
    """Fig. 5 at quick scale on one seed: DAgger and SHIV, then SHIV's random control."""
    out = tmp_path_factory.mktemp("finished") / "out"
    assert main([*ARGS, *EXTRA, "--out", str(out)]) == 0
    return out


def test_every_job_is_found_finished_where_its_run_wrote(reproduced):
    for plan in plans(reproduced):
        runs = finished_stage_runs(plan.sweep_dir, plan.overrides, plan.jobs)
        assert runs is not None and len(runs) == plan.n_runs
        assert {d for d, _ in runs} == run_dirs(plan)


def test_a_finished_reproduction_launches_nothing_again(reproduced, capsys):
    before = {p: p.read_bytes() for p in reproduced.glob("*.csv")}
    assert main([*ARGS, *EXTRA, "--out", str(reproduced)]) == 0
    printed = capsys.readouterr().err
    for plan in plans(reproduced):
        assert f"{plan.name} already finished, not launched" in printed
        assert attempts(reproduced, plan.name) == 1
        assert all((run_dir / REUSED_FILE).is_file() for run_dir in run_dirs(plan))
    assert {p: p.read_bytes() for p in reproduced.glob("*.csv") if p.name != "timing.csv"} == {
        p: b for p, b in before.items() if p.name != "timing.csv"
    }


def test_a_stage_with_a_run_to_do_is_launched(reproduced, capsys):
    main_stage, control = plans(reproduced)
    run_dir = control.sweep_dir / "random" / "seed0"
    (run_dir / MANIFEST_FILE).unlink()
    assert finished_stage_runs(control.sweep_dir, control.overrides, control.jobs) is None
    launched = attempts(reproduced, control.name)
    assert main([*ARGS, *EXTRA, "--out", str(reproduced)]) == 0
    printed = capsys.readouterr().err
    assert f"{main_stage.name} already finished, not launched" in printed
    assert attempts(reproduced, control.name) == launched + 1
    assert (run_dir / MANIFEST_FILE).is_file()


def test_another_config_is_not_taken_for_the_finished_runs(reproduced):
    (changed,) = [
        p for p in plans(reproduced, [*EXTRA, "domain.stop_cost=0.5"]) if p.kind == "main"
    ]
    assert finished_stage_runs(changed.sweep_dir, changed.overrides, changed.jobs) is None


def test_a_jobs_parameters_come_after_the_stages_overrides():
    overrides = ["sweep=fig5_needle", "hydra/launcher=joblib", "seed=1"]
    assert job_overrides(overrides, {"method": "shiv", "seed": "3"}) == [
        *overrides,
        "method=shiv",
        "seed=3",
    ]
