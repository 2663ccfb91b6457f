"""A reproduction's processes and its output directory: nothing outlives a
killed reproduction, one writer per output directory, a failed attempt keeps good output."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from shiv.app.run_identity import MANIFEST_FILE
from shiv.experiments.pipeline.driver import main

LINUX = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")


def descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (Linux /proc)."""
    found, todo = set(), [pid]
    while todo:
        parent = todo.pop()
        path = Path(f"/proc/{parent}/task/{parent}/children")
        try:
            kids = [int(c) for c in path.read_text().split()]
        except OSError:
            continue
        found.update(kids)
        todo.extend(kids)
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


@LINUX
@pytest.mark.slow
def test_no_process_outlives_a_reproduction_killed_with_sigkill(tmp_path):
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "shiv.experiments.reproduce",
        "--scope",
        "paper",
        "--scale",
        "quick",
        "--only",
        "table1_sigma_sensitivity",
        "--out",
        str(out),
    ]
    # A session of its own: its workers' process group is then the reproduction's, not this
    # test's, so the sweep below looks only at what the reproduction started (and never kills
    # pytest and what runs it).
    proc = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.monotonic() + 300
    seen: set[int] = set()
    while not list(out.rglob(MANIFEST_FILE)) and time.monotonic() < deadline:
        assert proc.poll() is None, "the reproduction ended before it could be killed"
        seen |= descendants(proc.pid)
        time.sleep(0.05)
    seen |= descendants(proc.pid)
    assert len(seen) >= 2, f"expected the pool's workers, saw {sorted(seen)}"
    groups = {os.getpgid(p) for p in seen if alive(p)} - {os.getpgid(0)}
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(5)
    left = [p for p in seen if alive(p)]
    in_groups = [
        int(d.name)
        for d in Path("/proc").iterdir()
        if d.name.isdigit() and alive(int(d.name)) and _pgid(int(d.name)) in groups
    ]
    for pid in {*left, *in_groups}:  # do not leave them computing if the test fails
        os.kill(pid, signal.SIGKILL)
    assert not left and not in_groups, f"still running 5 s after the kill: {left + in_groups}"


def _pgid(pid: int) -> int | None:
    try:
        return os.getpgid(pid)
    except ProcessLookupError:
        return None


def test_a_second_reproduction_into_the_same_directory_exits_at_once(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path;"
            "from shiv.experiments.pipeline.driver import OutputLock;"
            "lock = OutputLock(Path(sys.argv[1])); assert lock.acquire() is None;"
            "print('held', flush=True); time.sleep(60)",
            str(out),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        code = main(["--scale", "quick", "--only", "fig5_needle", "--out", str(out)])
    finally:
        holder.kill()
        holder.wait()
    assert code == 3
    err = capsys.readouterr().err
    assert f"pid {holder.pid} since" in err and "another reproduction" in err
    assert not (out / "sweeps").exists()


def test_a_failed_reproduction_keeps_the_good_output_it_found(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.csv").write_text("artifact,quantity\nfig5_needle,needle_query_reduction\n")
    (out / "REPORT.md").write_text("# a finished reproduction\n")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # Composes, but every run refuses it: each job fails in its worker.
    failing = ["--scope", "paper", "--scale", "quick", "--only", "fig5_needle", "--seeds", "1"]
    failing += ["--out", str(out), "eval_episodes=0"]
    assert main(failing) == 1
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert {k: v for k, v in after.items() if not k.startswith(".")} == before
    err = capsys.readouterr().err
    assert "left as it was" in err and "FAILED" in err and "eval_episodes" in err
    jobs = pd.read_csv(out / "logs" / "jobs.csv")
    assert set(jobs["status"]) == {"failed", "skipped"}
    assert (jobs.loc[jobs["status"] == "skipped", "kind"] == "random").all()
    assert main(failing) == 1
    assert list(pd.read_csv(out / "logs" / "attempts.csv")["exit_code"]) == [1, 1]


def test_progress_is_logged_in_plain_lines_without_a_terminal(capsys):
    from shiv.experiments.pipeline.progress import Progress

    with Progress(
        4, description="reproduce (paper, quick)", disable=True, log_every_s=0.0001
    ) as bar:
        time.sleep(0.01)
        bar.settle(ran=True, running=["fig5_needle"])
    err = capsys.readouterr().err
    assert "reproduce (paper, quick): 1/4 jobs settled (running fig5_needle)" in err
    assert "min left" in err
