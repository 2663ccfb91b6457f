"""The time table of a reproduction: runs, their seconds and the phases' shares per stage and
artifact, the walls the stages' jobs spanned, and the whole's wall from its invocations."""

from __future__ import annotations

import os
import time

import pandas as pd
import pytest

from shiv.experiments.pipeline.records import JobRecord, Records
from shiv.experiments.pipeline.timing import PHASES, main, run_seconds, timing_table


def _fake_run(run_dir, method, seconds, phases, logged=True):
    """A finished run whose log says it took ``seconds`` (or, without a log, whose .hydra
    record is ``seconds`` older than its manifest)."""
    (run_dir / ".hydra").mkdir(parents=True)
    row = {"method": method, "iteration": 0}
    row.update({f"time_{p}_s": phases.get(p, 0.0) for p in PHASES})
    pd.DataFrame([row]).to_csv(run_dir / "results.csv", index=False)
    (run_dir / ".hydra" / "config.yaml").write_text("{}\n")
    (run_dir / "manifest.json").write_text("{}\n")
    if logged:
        (run_dir / "shiv-run.log").write_text(
            f"[x][shiv.app.run][INFO] - run finished in {seconds} s; r\n"
        )
    start = time.time() - 1000
    os.utime(run_dir / ".hydra" / "config.yaml", (start, start))
    os.utime(run_dir / "manifest.json", (start + seconds, start + seconds))


@pytest.fixture
def reproduction(tmp_path):
    """Fig. 5's DAgger, SHIV and random runs and an ablation's SHIV run, settled by two
    invocations (the second reusing what the first finished), as jobs.csv records them."""
    sweep = tmp_path / "sweeps" / "quick" / "fig5_needle"
    runs = {
        "dagger": (sweep / "dagger" / "seed0", 10.0, {"rollout": 4.0, "eval": 1.0}),
        "shiv": (sweep / "shiv" / "seed0", 6.0, {"rollout": 2.0, "selector_fit": 1.0}),
        "random": (sweep / "random" / "seed0", 4.0, {"rollout": 1.0}),
        "ablation": (
            tmp_path / "sweeps" / "quick" / "ablations" / "x" / "shiv" / "seed0",
            5.0,
            {"audit": 5.0},
        ),
    }
    for name, (run_dir, seconds, phases) in runs.items():
        _fake_run(run_dir, "shiv" if name == "ablation" else name, seconds, phases)
    records = Records(tmp_path / "logs")
    records.logs.mkdir(parents=True)
    records.open_attempt(0.0, "study", "quick", 2)

    def job(attempt, name, stage, artifact, kind, start, end, status="done"):
        run_dir = runs[name][0]
        records.attempt = attempt
        records.add_job(
            JobRecord(
                attempt,
                f"{stage}:{name}",
                stage,
                artifact,
                kind,
                str(run_dir),
                "",
                "w",
                start,
                end,
                runs[name][1],
                status == "reused",
                status,
            )
        )

    job(1, "dagger", "fig5_needle", "fig5_needle", "main", 0.0, 11.0)
    job(1, "shiv", "fig5_needle", "fig5_needle", "main", 0.0, 7.0)
    records.close_attempt(12.0, 130)
    records.open_attempt(100.0, "study", "quick", 2)
    job(2, "dagger", "fig5_needle", "fig5_needle", "main", 0.0, 0.1, "reused")
    job(2, "shiv", "fig5_needle", "fig5_needle", "main", 0.0, 0.1, "reused")
    job(2, "random", "fig5_needle+random", "fig5_needle", "random", 1.0, 6.0)
    job(2, "ablation", "ablation:x", "fig5_needle", "ablation", 2.0, 8.0)
    records.close_attempt(9.0, 0)
    return tmp_path


def _row(table, stage, artifact=None):
    rows = table[table["stage"] == stage]
    if artifact is not None:
        rows = rows[rows["artifact"] == artifact]
    (row,) = rows.to_dict("records")
    return row


def test_each_stage_counts_its_runs_seconds_phases_and_wall(reproduction):
    table = timing_table(reproduction)
    main_stage = _row(table, "fig5_needle")
    assert main_stage["runs"] == 2 and main_stage["run_s"] == pytest.approx(16.0)
    assert main_stage["wall_s"] == pytest.approx(11.0)  # the first invocation's; reused: free
    assert main_stage["share_rollout"] == pytest.approx(6.0 / 16.0)
    assert main_stage["share_other"] == pytest.approx((16.0 - 8.0) / 16.0)
    control = _row(table, "fig5_needle+random")
    assert control["runs"] == 1 and control["wall_s"] == pytest.approx(5.0)
    ablation = _row(table, "ablation:x")
    assert ablation["artifact"] == "ablations" and ablation["runs"] == 1
    artifact = _row(table, "all", "fig5_needle")
    assert artifact["runs"] == 3 and artifact["run_s"] == pytest.approx(20.0)


def test_the_whole_wall_is_the_invocations_own(reproduction):
    whole = _row(timing_table(reproduction), "all", "all")
    assert whole["runs"] == 4 and whole["run_s"] == pytest.approx(25.0)
    assert whole["wall_s"] == pytest.approx(12.0 + 9.0)


def test_a_reproduction_without_a_job_table_gets_its_runs_from_directories(tmp_path):
    sweep = tmp_path / "sweeps" / "quick" / "fig5_needle"
    _fake_run(sweep / "dagger" / "seed0", "dagger", 10.0, {"rollout": 4.0}, logged=False)
    table = timing_table(tmp_path)
    row = _row(table, "fig5_needle")
    assert row["runs"] == 1 and row["run_s"] == pytest.approx(10.0, abs=0.01)
    assert pd.isna(row["wall_s"])


def test_a_directory_without_runs_is_one_line(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    assert "holds no run of a reproduction" in capsys.readouterr().err


def test_a_run_reused_keeps_the_seconds_its_log_gives(tmp_path):
    run_dir = tmp_path / "run"
    _fake_run(run_dir, "shiv", 7.5, {})
    (run_dir / ".hydra" / "config.yaml").touch()  # a resumed sweep rewrites the record
    assert run_seconds(run_dir) == pytest.approx(7.5)


def test_the_table_is_written_and_printed(reproduction, capsys):
    assert main([str(reproduction), "--markdown"]) == 0
    assert (reproduction / "timing.csv").is_file()
    assert "| fig5_needle | fig5_needle |" in capsys.readouterr().out
