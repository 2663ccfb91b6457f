"""An interrupted reproduction resumes: a killed reproduction recomputes no finished run
and writes the same artifacts as an uninterrupted one (the real pipeline on the smallest
sweep: needle, quick, one seed; the slow variant kills a parallel sweep of four runs); the
progress bar's estimate rests on this reproduction's runs; every attempt's time is kept."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from shiv.app.run_identity import MANIFEST_FILE
from shiv.experiments.pipeline.driver import main
from shiv.experiments.pipeline.plan import plan_all
from shiv.experiments.pipeline.records import CUT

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


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"


def kill_after_first_run(command: list[str], out: Path) -> dict[Path, tuple[int, int]]:
    """Start ``command``; once a run has finished, kill -9 the reproduction alone (its
    workers must die with it).

    Returns the runs finished at the kill (a results.csv whose manifest is not yet written
    belongs to a run that did not finish, and is rightly recomputed)."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not list(out.rglob(MANIFEST_FILE)) and time.monotonic() < deadline:
        assert proc.poll() is None, "the reproduction ended before it could be interrupted"
        time.sleep(0.05)
    workers = children(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if alive(w)], "a worker outlived its reproduction"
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
    attempts = pd.read_csv(out / "logs" / "attempts.csv")
    cut = attempts[attempts["exit_code"] == CUT]
    assert len(cut) == 1 and cut["wall_s"].iloc[0] > 0, "the killed attempt's time was lost"
    assert attempts["exit_code"].notna().all()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_killed_reproduction_resumes_without_recomputing(tmp_path):
    """Needle DAgger, SHIV and SHIV's random control one after the other; kill -9
    everything after the first."""
    args = ["--scope", "paper", "--scale", "quick", "--only", "fig5_needle", "--seeds", "1"]
    resume_equals_uninterrupted(tmp_path, [*args, "--jobs", "1"], n_runs=3)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_hard_kill_of_a_parallel_sweep_then_resume(tmp_path):
    """Six needle runs (two seeds of DAgger, SHIV, random) on two workers; kill -9 the
    reproduction once the first has finished."""
    resume_equals_uninterrupted(
        tmp_path,
        ["--scope", "paper", "--scale", "quick", "--only", "fig5_needle", "--seeds", "2"],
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


def test_the_time_left_rests_on_the_jobs_this_reproduction_ran(monkeypatch):
    from shiv.experiments.pipeline import progress as progress_module

    clock = [100.0]
    monkeypatch.setattr(progress_module.time, "monotonic", lambda: clock[0])
    with progress_module.Progress(10, disable=True, log_every_s=0) as bar:
        assert bar.eta_s() is None
        for _ in range(4):  # found finished: no time spent, no pace to judge by
            bar.settle(ran=False, running=[])
        assert bar.eta_s() is None
        clock[0] += 60.0
        bar.settle(ran=True, running=["fig3_driving"])
        assert bar.settled == 5 and bar.ran == 1
        assert bar.eta_s() == pytest.approx(60.0 * 5)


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


class Interrupting:
    """An executor whose jobs never finish: the reproduction is interrupted (``stop``)."""

    free = 1

    def __init__(self, stop: type[BaseException]) -> None:
        self.stop = stop

    def submit(self, payload: dict) -> None:
        pass

    def next_outcome(self, timeout: float) -> dict | None:
        raise self.stop

    def close(self, kill: bool = False) -> None:
        pass


def test_a_resumed_reproduction_keeps_the_times_of_earlier_invocations(tmp_path, monkeypatch):
    """An interrupted invocation records its end (exit 130) and the next one adds its row,
    so the time table counts every attempt (``logs/attempts.csv``)."""
    from shiv.experiments.pipeline import driver as rep

    plans = plan_all(["fig5_needle"], "quick", tmp_path / "out" / "sweeps", 1, [])
    out = tmp_path / "out"
    monkeypatch.setattr(rep, "executor", lambda launcher, workers: Interrupting(KeyboardInterrupt))
    assert rep._reproduce_locked(plans, out, "quick", "paper", "pool", 1, False) == 130
    first = pd.read_csv(out / "logs" / "attempts.csv")
    assert list(first["exit_code"]) == [130] and first["wall_s"].iloc[0] > 0
    assert rep._reproduce_locked(plans, out, "quick", "paper", "pool", 1, False) == 130
    both = pd.read_csv(out / "logs" / "attempts.csv")
    assert list(both["attempt"]) == [1, 2] and list(both["exit_code"]) == [130, 130]


def test_an_attempt_cut_without_a_word_is_closed_on_resuming(tmp_path, monkeypatch):
    """An invocation's row is written open when it starts; if its process dies unrecorded
    (kill -9, the machine stops), the next invocation closes that row with exit code CUT and
    the wall time to the end of the last job it settled."""
    from shiv.experiments.pipeline import driver as rep
    from shiv.experiments.pipeline.records import JobRecord, Records

    class Killed(BaseException):
        """Stands for the end of the process: nothing after it runs."""

    plans = plan_all(["fig5_needle"], "quick", tmp_path / "out" / "sweeps", 1, [])
    out = tmp_path / "out"
    monkeypatch.setattr(rep, "executor", lambda launcher, workers: Interrupting(Killed))
    with pytest.raises(Killed):
        rep._reproduce_locked(plans, out, "quick", "paper", "pool", 1, False)
    records = Records(out / "logs")
    open_row = pd.read_csv(out / "logs" / "attempts.csv")
    assert open_row["exit_code"].isna().all()
    records.attempt = 1
    records.add_job(
        JobRecord(1, "j", "s", "fig5_needle", "main", "", "", "", 1.0, 42.0, 41.0, False, "done")
    )
    monkeypatch.setattr(rep, "executor", lambda launcher, workers: Interrupting(KeyboardInterrupt))
    rep._reproduce_locked(plans, out, "quick", "paper", "pool", 1, False)
    rows = pd.read_csv(out / "logs" / "attempts.csv")
    assert list(rows["exit_code"]) == [CUT, 130]
    assert rows["wall_s"].iloc[0] == 42.0
