"""An interrupted reproduction resumes: a killed reproduction recomputes no finished run
and writes the same artifacts as an uninterrupted one (the real pipeline on the smallest
sweep: needle, quick, one seed; the slow variant kills a parallel sweep of four runs); the
progress bar counts only this reproduction's runs; stage times survive every attempt."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from synthetic_runs import write_run

from shiv.app.run_identity import MANIFEST_FILE
from shiv.experiments.pipeline.driver import main
from shiv.experiments.pipeline.plan import plan_all
from shiv.experiments.pipeline.stages import CUT

ARTIFACT_FILES = [
    "fig5_needle.csv",
    "fig5_needle.png",
    "fig5_needle_reduction.csv",
    "fig5_needle_reduction_curve.csv",
    "fig5_needle_reduction_curve.png",
    "fig5_needle_random.csv",
    "ablations.csv",
    "summary.csv",
    "REPORT.md",
]


def artifact_bytes(out: Path) -> dict[str, bytes]:
    return {name: (out / name).read_bytes() for name in ARTIFACT_FILES}


def run_stats(out: Path, finished_only: bool = False) -> dict[Path, tuple[int, int]]:
    """(inode, mtime) of every results.csv below ``out``; with ``finished_only``, only of
    runs that declared themselves finished (``manifest.json``, written last)."""
    return {
        p: (p.stat().st_ino, p.stat().st_mtime_ns)
        for p in out.rglob("results.csv")
        if not finished_only or (p.parent / MANIFEST_FILE).is_file()
    }


def children(pid: int) -> list[int]:
    """Direct children of ``pid`` (Linux /proc)."""
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


def kill_after_first_run(command: list[str], out: Path) -> dict[Path, tuple[int, int]]:
    """Start ``command``; once a run has finished, kill -9 it and every sweep process.

    Returns the runs finished at the kill (a results.csv whose manifest is not yet written
    belongs to a run that did not finish, and is rightly recomputed)."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not list(out.rglob(MANIFEST_FILE)) and time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        time.sleep(0.05)
    sweep_groups = children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for group in sweep_groups:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(group, signal.SIGKILL)
    time.sleep(0.5)
    return run_stats(out / "sweeps", finished_only=True)


def resume_equals_uninterrupted(tmp_path: Path, args: list[str], n_runs: int) -> None:
    reference = tmp_path / "reference"
    assert main([*args, "--out", str(reference)]) == 0
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "shiv.experiments.reproduce", *args, "--out", str(out)]
    survived = kill_after_first_run(command, out)
    assert 1 <= len(survived) < n_runs, "the kill came too late to test anything"
    assert not (out / "summary.csv").exists()

    assert main([*args, "--out", str(out)]) == 0
    after = run_stats(out / "sweeps")
    assert len(after) == n_runs
    assert all(after[p] == stat for p, stat in survived.items()), "a finished run was redone"
    assert artifact_bytes(out) == artifact_bytes(reference)
    summary = pd.read_csv(out / "summary.csv")
    assert (summary["scale"] == "quick").all()
    stages = pd.read_csv(out / "logs" / "stages.csv")
    cut = stages[stages["exit_code"] == CUT]
    assert len(cut) == 1 and cut["wall_s"].iloc[0] > 0, "the killed attempt's time was lost"
    assert stages["exit_code"].notna().all()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_killed_reproduction_resumes_without_recomputing(tmp_path):
    """Needle DAgger, SHIV and SHIV's random control one after the other; kill -9
    everything after the first."""
    args = [
        "--scale",
        "quick",
        "--only",
        "fig5_needle",
        "--seeds",
        "1",
        "--no-ablations",
        "hydra.launcher.n_jobs=1",
    ]
    resume_equals_uninterrupted(tmp_path, args, n_runs=3)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_hard_kill_of_a_parallel_sweep_then_resume(tmp_path):
    """Six needle runs (two seeds of DAgger, SHIV, random) on every core; kill -9 everything
    once the first has finished."""
    resume_equals_uninterrupted(
        tmp_path,
        ["--scale", "quick", "--only", "fig5_needle", "--seeds", "2", "--no-ablations"],
        n_runs=6,
    )


def test_an_unreached_headline_threshold_has_no_interval_in_the_summary(tmp_path):
    from shiv.experiments.artifacts.learning_curve import reduction_rows

    pd.DataFrame(
        {
            "threshold": [0.9, 0.8],
            "labels_shiv": [float("nan"), 314.0],
            "labels_dagger": [float("nan"), 555.0],
            "reduction": [float("nan"), 0.43],
            "ci_low": [0.33, 0.35],
            "ci_high": [0.64, 0.53],
            "n_seeds": [40, 40],
        }
    ).to_csv(tmp_path / "fig5_needle_reduction.csv", index=False)
    row, level, *_ = reduction_rows("fig5_needle", tmp_path)
    assert row["quantity"] == "needle_query_reduction"
    assert level["quantity"] == "needle_headline_level" and level["ours"] == 0.9
    assert all(row[k] != row[k] for k in ("ours", "ci_low", "ci_high"))


def test_progress_counts_only_runs_finished_or_reused_by_this_reproduction(tmp_path):
    import os

    from shiv.app.run_identity import mark_reused
    from shiv.experiments.pipeline.progress import count_finished

    sweep = tmp_path / "sweep"
    stale, reused, fresh = (sweep / name for name in ("stale", "reused", "fresh"))
    for run_dir in (stale, reused, fresh):
        write_run(run_dir, [{"config_hash": "abc"}])
        os.utime(run_dir / "results.csv", (1_000_000, 1_000_000))
    unfinished = sweep / "killed"
    unfinished.mkdir()
    (unfinished / "results.csv").write_text("config_hash\nabc\n")  # no manifest
    (tmp_path / "stamp").write_text("")
    since = (tmp_path / "stamp").stat().st_mtime
    dirs = [(sweep, 4)]
    assert count_finished(dirs) == 3
    assert count_finished(dirs, since) == 0
    mark_reused(reused, "abc")
    write_run(fresh, [{"config_hash": "def"}])
    assert count_finished(dirs, since) == 2
    assert count_finished([(sweep, 1)], since) == 1


def test_reusing_a_finished_run_leaves_its_results_untouched_and_marks_it(tmp_path):
    from hydra import compose, initialize_config_module

    from shiv.app.config import register_configs
    from shiv.app.run import run
    from shiv.app.run_identity import REUSED_FILE

    register_configs()
    with initialize_config_module(config_module="shiv.conf", version_base=None):
        cfg = compose("config", overrides=["scale=quick", "iterations=1", "progress=false"])
    first = run(cfg, output_dir=tmp_path)
    stat = (tmp_path / "results.csv").stat()
    assert not (tmp_path / REUSED_FILE).exists()
    again = run(cfg, output_dir=tmp_path)
    after = (tmp_path / "results.csv").stat()
    assert (after.st_ino, after.st_mtime_ns) == (stat.st_ino, stat.st_mtime_ns)
    assert (tmp_path / REUSED_FILE).is_file()
    pd.testing.assert_frame_equal(again, pd.read_csv(tmp_path / "results.csv"))
    assert again["cost"].tolist() == first["cost"].tolist()


def test_a_resumed_reproduction_keeps_the_stage_times_of_earlier_invocations(tmp_path, monkeypatch):
    """An interrupted stage records the time it ran, and the next invocation adds its rows to
    the earlier ones, so the time table counts every attempt (``logs/stages.csv``)."""
    from shiv.experiments.pipeline import driver as rep
    from shiv.experiments.pipeline.stages import STAGES_FILE

    plans = [
        p for p in plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, []) if p.ablation
    ][:2]
    out = tmp_path / "out"

    def interrupted(plan, log, env):
        raise KeyboardInterrupt

    monkeypatch.setattr(rep, "run_sweep", interrupted)
    assert rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 6, False) == 130
    first = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(first["stage"]) == [plans[0].name] and list(first["exit_code"]) == [130]
    monkeypatch.setattr(rep, "run_sweep", lambda plan, log, env: 1)
    rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 6, False)
    both = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(both["stage"]) == [plans[0].name, plans[0].name]
    assert list(both["exit_code"]) == [130, 1]


def test_a_stage_cut_without_a_word_is_timed_from_its_log_on_resuming(tmp_path, monkeypatch):
    """A stage's line is written open before it launches; if its process dies unrecorded
    (kill -9, the machine stops), the next invocation closes that line with the wall time of
    the stage's log (its attempt's start line to its last write) and exit code CUT."""
    import os
    from datetime import datetime

    from shiv.experiments.pipeline import driver as rep
    from shiv.experiments.pipeline.stages import STAGES_FILE
    from shiv.experiments.pipeline.timing import timing_table

    plans = [
        p for p in plan_all(["fig5_needle"], "quick", tmp_path, "joblib", None, []) if p.ablation
    ][:1]
    out = tmp_path / "out"
    started = datetime(2026, 12, 24, 10, 0, 0)

    class Killed(BaseException):
        """Stands for the end of the process: nothing after it runs."""

    def killed(plan, log, env):
        open_line = pd.read_csv(out / "logs" / STAGES_FILE)
        assert list(open_line["stage"]) == [plan.name] and open_line["exit_code"].isna().all()
        log.write_text(f"=== attempt started {started:%Y-%m-%d %H:%M:%S} (reproduction pid 1)\n")
        os.utime(log, (started.timestamp() + 42, started.timestamp() + 42))
        raise Killed

    monkeypatch.setattr(rep, "run_sweep", killed)
    with pytest.raises(Killed):
        rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 3, False)
    monkeypatch.setattr(rep, "run_sweep", lambda plan, log, env: 1)
    rep._reproduce_locked(plans, out, tmp_path, "quick", "joblib", 3, False)
    rows = pd.read_csv(out / "logs" / STAGES_FILE)
    assert list(rows["stage"]) == [plans[0].name] * 2
    assert list(rows["exit_code"]) == [CUT, 1]
    assert rows["wall_s"].iloc[0] == 42.0
    stage = timing_table(out).query("stage == @plans[0].name")
    assert float(stage["wall_s"].iloc[0]) == pytest.approx(42.0 + rows["wall_s"].iloc[1])
