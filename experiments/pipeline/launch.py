"""Launching one stage's sweep as a process group that cannot outlive the reproduction.

A stage runs as ``shiv-run -m`` in a subprocess (:mod:`shiv.experiments.pipeline.sweep_process`),
the leader of its own process group, asked by the kernel to receive SIGTERM when the
reproduction dies, however it dies (even ``kill -9``); its output is appended to the stage's
log under an attempt line (:mod:`shiv.experiments.pipeline.stages`).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
from pathlib import Path

from shiv.experiments.pipeline.plan import SweepPlan
from shiv.experiments.pipeline.stages import attempt_header

_LIBC = ctypes.CDLL(None) if sys.platform.startswith("linux") else None

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child, before exec: SIGTERM it when the reproduction dies, even by SIGKILL.

    Only the prctl call runs between fork and exec (libc is loaded beforehand), which keeps
    the hook safe while the progress thread runs.
    """
    if _LIBC is not None:
        _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _stop(proc: subprocess.Popen, grace_s: float = 10.0) -> None:
    """Terminate a sweep's process group (launcher and its workers), then kill it."""
    for sig, wait in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def run_sweep(plan: SweepPlan, log_path: Path, env: dict[str, str]) -> int:
    """Launch one sweep and wait; its output is appended to ``log_path`` under a header line
    per attempt. Returns the exit code.

    The sweep runs in its own process group so that an interrupt stops the launcher and
    every worker it started, and nothing is left computing behind a stopped reproduction.
    """
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "a") as log:
        log.write(attempt_header())
        log.write(" ".join(plan.command()) + "\n")
        log.flush()
        proc = subprocess.Popen(
            plan.command(),
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
            process_group=0,
            preexec_fn=_die_with_parent,
        )
        try:
            return proc.wait()
        except BaseException:
            _stop(proc)
            raise


def sweep_env(launcher: str) -> dict[str, str]:
    """The environment of a sweep subprocess."""
    env = {**os.environ, "HYDRA_FULL_ERROR": "1", "PYTHONUNBUFFERED": "1"}
    if launcher.startswith("ray"):
        env.setdefault("RAY_AUTH_MODE", "disabled")
    return env
