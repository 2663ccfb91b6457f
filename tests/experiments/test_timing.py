"""The time table of a reproduction: runs, their seconds and the phases' shares per stage."""

from __future__ import annotations

import os
import time

import pandas as pd
import pytest

from shiv.experiments.pipeline.timing import PHASES, main, run_seconds, timing_table


def _fake_run(run_dir, method, seconds, phases):
    """A finished run: .hydra at its start, the manifest ``seconds`` later."""
    (run_dir / ".hydra").mkdir(parents=True)
    row = {"method": method, "iteration": 0}
    row.update({f"time_{p}_s": phases.get(p, 0.0) for p in PHASES})
    pd.DataFrame([row]).to_csv(run_dir / "results.csv", index=False)
    (run_dir / ".hydra" / "config.yaml").write_text("{}\n")
    (run_dir / "manifest.json").write_text("{}\n")
    start = time.time() - 1000
    os.utime(run_dir / ".hydra" / "config.yaml", (start, start))
    os.utime(run_dir / "manifest.json", (start + seconds, start + seconds))


@pytest.fixture
def reproduction(tmp_path):
    sweep = tmp_path / "sweeps" / "quick" / "fig5_needle"
    _fake_run(sweep / "dagger" / "seed0", "dagger", 10.0, {"rollout": 4.0, "eval": 1.0})
    _fake_run(sweep / "shiv" / "seed0", "shiv", 6.0, {"rollout": 2.0, "selector_fit": 1.0})
    _fake_run(sweep / "random" / "seed0", "random", 4.0, {"rollout": 1.0})
    (sweep / "shiv" / "seed1").mkdir()  # unfinished: no results, not counted
    ablation = tmp_path / "sweeps" / "quick" / "ablations" / "needle_x"
    _fake_run(ablation / "shiv" / "seed0", "shiv", 5.0, {"audit": 5.0})
    return tmp_path, sweep, ablation


def _write_stages(out, rows):
    """``logs/stages.csv`` as the reproduction writes it: (stage, artifact, kind, sweep_dir,
    wall_s[, exit_code]) per row; the columns are as many as the rows' fields."""
    (out / "logs").mkdir()
    columns = ["stage", "artifact", "kind", "sweep_dir", "wall_s", "exit_code"][: len(rows[0])]
    pd.DataFrame(rows, columns=columns).to_csv(out / "logs" / "stages.csv", index=False)


def _row(table, stage, artifact=None):
    rows = table[table["stage"] == stage]
    if artifact is not None:
        rows = rows[rows["artifact"] == artifact]
    (row,) = rows.to_dict("records")
    return row


def test_stages_recorded_by_the_reproduction_split_runs_and_phases(reproduction):
    out, sweep, ablation = reproduction
    _write_stages(
        out,
        [
            ("fig5_needle", "fig5_needle", "main", str(sweep), 30.0),
            ("fig5_needle+random", "fig5_needle", "random", str(sweep), 8.0),
            ("ablation:needle_x", "fig5_needle", "ablation", str(ablation), 7.0),
        ],
    )
    table = timing_table(out)
    main_stage = _row(table, "fig5_needle")
    assert main_stage["runs"] == 2 and main_stage["run_s"] == pytest.approx(16.0, abs=0.01)
    assert main_stage["wall_s"] == 30.0
    assert main_stage["share_rollout"] == pytest.approx(6.0 / 16.0, abs=1e-3)
    assert main_stage["share_other"] == pytest.approx(1 - 8.0 / 16.0, abs=1e-3)
    control = _row(table, "fig5_needle+random")
    assert control["runs"] == 1 and control["run_s"] == pytest.approx(4.0, abs=0.01)
    assert _row(table, "ablation:needle_x")["artifact"] == "ablations"
    assert _row(table, "all", "fig5_needle")["runs"] == 3
    whole = _row(table, "all", "all")
    assert whole["runs"] == 4 and whole["wall_s"] == pytest.approx(45.0)
    assert whole["share_audit"] == pytest.approx(5.0 / 25.0, abs=1e-3)


def test_an_older_reproduction_gets_its_stages_from_directories_and_logs(reproduction, capsys):
    out, sweep, _ = reproduction
    (out / "logs").mkdir()
    log = out / "logs" / "fig5_needle.log"
    started = time.time() - 500
    stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started))
    log.write_text(f"=== attempt started {stamp} (reproduction pid 1)\n")
    os.utime(log, (started + 42, started + 42))
    assert main([str(out)]) == 0
    table = pd.read_csv(out / "timing.csv")
    assert _row(table, "fig5_needle")["wall_s"] == pytest.approx(42.0, abs=1.0)
    assert _row(table, "fig5_needle+random")["runs"] == 1
    assert pd.isna(_row(table, "ablation:needle_x")["wall_s"])
    assert "fig5_needle+random" in capsys.readouterr().out


def test_a_directory_without_sweeps_is_one_line(tmp_path, capsys):
    assert main([str(tmp_path), "--no-write"]) == 2
    assert "no sweep" in capsys.readouterr().err


def test_an_ablations_random_control_is_its_own_stage_and_no_run_counts_twice(reproduction):
    out, sweep, ablation = reproduction
    _fake_run(ablation / "random" / "seed0", "random", 3.0, {"rollout": 1.0})
    _write_stages(
        out,
        [
            ("fig5_needle", "fig5_needle", "main", str(sweep), 30.0),
            ("fig5_needle+random", "fig5_needle", "random", str(sweep), 8.0),
            ("ablation:needle_x", "fig5_needle", "ablation", str(ablation), 7.0),
            ("ablation:needle_x+random", "fig5_needle", "ablation_random", str(ablation), 4.0),
        ],
    )
    table = timing_table(out)
    assert _row(table, "ablation:needle_x")["runs"] == 1
    control = _row(table, "ablation:needle_x+random")
    assert control["runs"] == 1 and control["artifact"] == "ablations"
    assert _row(table, "all", "all")["runs"] == 5


def test_a_run_reused_by_a_resumed_sweep_keeps_the_seconds_its_log_gives(reproduction):
    """A resumed sweep rewrites the ``.hydra`` record of a finished run after its manifest;
    its seconds are then the ones its log recorded on finishing, not zero."""
    out, sweep, _ = reproduction
    run_dir = sweep / "dagger" / "seed0"
    (run_dir / "shiv-run.log").write_text(
        "[t][shiv.app.run][INFO] - run finished in 35.5 s; results in x\n"
        "[t][shiv.app.run][INFO] - x already holds a finished run of this config\n"
    )
    later = time.time()
    os.utime(run_dir / ".hydra" / "config.yaml", (later, later))
    assert run_seconds(run_dir) == pytest.approx(35.5)
    assert run_seconds(sweep / "shiv" / "seed0") == pytest.approx(6.0, abs=0.01)


def test_a_stage_run_in_several_invocations_sums_their_wall_seconds(reproduction):
    out, sweep, _ = reproduction
    _write_stages(
        out,
        [
            ("fig5_needle", "fig5_needle", "main", str(sweep), 30.0, 130),
            ("fig5_needle", "fig5_needle", "main", str(sweep), 12.0, 0),
            ("fig5_needle+random", "fig5_needle", "random", str(sweep), 8.0, 0),
        ],
    )
    table = timing_table(out)
    assert _row(table, "fig5_needle")["wall_s"] == pytest.approx(42.0)
    assert _row(table, "all", "all")["wall_s"] == pytest.approx(50.0)
