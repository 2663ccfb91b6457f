"""A single run survives Ctrl-C: finished iterations are written at once, one line says how
to resume, and the same command continues to results equal to an uninterrupted run's."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from shiv.app.config import ConfigError
from shiv.app.run import prepare_run_dir
from shiv.app.run_identity import CHECKPOINT_PREFIX, MANIFEST_FILE, finished_results, run_id
from shiv.app.validation import validate

SHIV_RUN = Path(sys.executable).with_name("shiv-run")
#: Columns that measure time, which no two runs share.
TIMING = ("wall_time_s",)


def _values(frame: pd.DataFrame) -> pd.DataFrame:
    keep = [c for c in frame if not (c.startswith("time_") or c in TIMING or c == "config_hash")]
    return frame[keep].reset_index(drop=True)


def _run_dir(cwd: Path) -> Path:
    (found,) = (cwd / "outputs" / "runs").glob("*/*/seed*")
    return found


def _default_sigint() -> None:
    """In the child: Ctrl-C's default disposition, which a suite started in the background of
    a non-interactive shell would otherwise pass on as 'ignored' (Python then installs no
    KeyboardInterrupt handler and the run never sees the interrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt_after(args: list[str], cwd: Path, rows: int) -> tuple[int, str]:
    """Start ``shiv-run args`` in ``cwd``, send SIGINT once results.csv has ``rows`` rows;
    return the exit code and everything printed after the interrupt."""
    out, err = cwd / "stdout.txt", cwd / "stderr.txt"
    with out.open("w") as o, err.open("w") as e:
        proc = subprocess.Popen(
            [str(SHIV_RUN), *args], cwd=cwd, stdout=o, stderr=e, preexec_fn=_default_sigint
        )
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline and proc.poll() is None:
            csvs = list((cwd / "outputs").glob("runs/*/*/seed*/results.csv"))
            if csvs and len(pd.read_csv(csvs[0])) >= rows:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        before = out.stat().st_size, err.stat().st_size
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=120)
    after = out.read_text()[before[0] :] + err.read_text()[before[1] :]
    return rc, after


def _resume_and_compare(
    args: list[str], tmp_path: Path, rows: int, *, checkpointed: bool = True
) -> None:
    interrupted = tmp_path / "interrupted"
    interrupted.mkdir()
    rc, printed = _interrupt_after(args, interrupted, rows)
    lines = [line for line in printed.splitlines() if line.strip()]
    assert rc == 130, printed
    assert len(lines) <= 3 and "Traceback" not in printed, printed
    assert "run the same command again to resume" in lines[-1]
    run_dir = _run_dir(interrupted)
    partial = pd.read_csv(run_dir / "results.csv")
    assert len(partial) >= rows and not (run_dir / MANIFEST_FILE).exists()
    assert bool(list(run_dir.glob(f"{CHECKPOINT_PREFIX}*.pkl"))) == checkpointed
    resumed = subprocess.run([str(SHIV_RUN), *args], cwd=interrupted, capture_output=True)
    assert resumed.returncode == 0, resumed.stderr.decode()[-2000:]
    resume_log = (resumed.stdout + resumed.stderr).decode()
    assert ("resuming" in resume_log) == checkpointed
    if checkpointed:  # it continues right after the last iteration results.csv held
        assert f"after iteration {len(partial) - 1}\n" in resume_log, resume_log
    assert _run_dir(interrupted) == run_dir
    assert not list(run_dir.glob(f"{CHECKPOINT_PREFIX}*.pkl"))
    fingerprint = pd.read_csv(run_dir / "results.csv")["config_hash"].iloc[0]
    resumed_results = finished_results(run_dir, str(fingerprint))
    assert resumed_results is not None
    whole = tmp_path / "whole"
    whole.mkdir()
    done = subprocess.run([str(SHIV_RUN), *args], cwd=whole, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    uninterrupted = pd.read_csv(_run_dir(whole) / "results.csv")
    pd.testing.assert_frame_equal(_values(resumed_results), _values(uninterrupted))


NEEDLE = ["domain=needle", "scale=quick", "iterations=8", "progress=false", "pictures=false"]


def test_needle_run_interrupted_after_two_iterations_resumes_to_equal_results(tmp_path):
    _resume_and_compare([*NEEDLE, "checkpoint_every_s=0"], tmp_path, rows=2)


def test_ctrl_c_before_the_first_checkpoint_is_due_still_resumes_after_the_finished_ones(
    tmp_path,
):
    """Issue 38: with the default interval (30 s) no checkpoint is due in a short run, yet
    Ctrl-C after its second iteration writes one of the finished iterations: the same command
    resumes at the third and ends with an uninterrupted run's results.csv."""
    _resume_and_compare([*NEEDLE, "eval_episodes=6"], tmp_path, rows=2)


@pytest.mark.slow
def test_driving_run_interrupted_after_two_iterations_resumes_to_equal_results(tmp_path):
    args = ["domain=driving", "method=shiv", "scale=quick", "checkpoint_every_s=0"]
    _resume_and_compare(args, tmp_path, rows=2)


def test_run_directory_is_named_after_the_config(compose_cfg):
    def run_dir(overrides):
        cfg = compose_cfg(overrides, hydra_cfg=True)
        return OmegaConf.to_container(cfg.hydra.run, resolve=True)["dir"]

    first = run_dir(["domain=needle", "seed=3"])
    assert first == run_dir(["domain=needle", "seed=3"])
    assert first.startswith("outputs/runs/needle/shiv/seed3-")
    assert first != run_dir(["domain=needle", "seed=3", "method.nu=0.2"])
    assert first == run_dir(["domain=needle", "seed=3", "progress=false"])


def test_run_id_ignores_hydra_and_bookkeeping(compose_cfg):
    cfg = compose_cfg(["domain=needle"])
    with_hydra = compose_cfg(["domain=needle"], hydra_cfg=True)
    assert run_id(_root_=cfg) == run_id(_root_=with_hydra)


def test_prepare_run_dir_leaves_no_manifest_and_only_this_configs_checkpoint(tmp_path):
    (tmp_path / MANIFEST_FILE).write_text("{}")
    (tmp_path / f"{CHECKPOINT_PREFIX}other.pkl").write_bytes(b"x")
    (tmp_path / f"{CHECKPOINT_PREFIX}mine.pkl").write_bytes(b"x")
    checkpoint = prepare_run_dir(tmp_path, "mine", keep_checkpoint=True)
    assert checkpoint.name == f"{CHECKPOINT_PREFIX}mine.pkl" and checkpoint.exists()
    assert not (tmp_path / MANIFEST_FILE).exists()
    assert not (tmp_path / f"{CHECKPOINT_PREFIX}other.pkl").exists()
    assert not prepare_run_dir(tmp_path, "mine", keep_checkpoint=False).exists()


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("eval_episodes=0", "eval_episodes=0"),
        ("eval_episodes=-2", "eval_episodes=-2"),
        ("eval_horizon=0", "eval_horizon=0"),
        ("checkpoint_every_s=-1", "checkpoint_every_s=-1.0"),
    ],
)
def test_bad_evaluation_settings_fail_in_validation(compose_cfg, override, key):
    with pytest.raises(ConfigError, match=f"^{key} is not allowed") as err:
        validate(compose_cfg(["domain=needle", override]))
    assert "\n" not in str(err.value)


def test_evaluation_settings_default_to_the_domains(compose_cfg):
    cfg = compose_cfg(["domain=needle", "domain.eval_episodes=4", "domain.eval_horizon=7"])
    assert (cfg.eval_episodes, cfg.eval_horizon, cfg.audit) == (4, 7, True)
    validate(cfg)
    quick = compose_cfg(["domain=needle", "scale=quick", "domain.quick.eval_episodes=2"])
    assert quick.eval_episodes == 2
    assert compose_cfg(["domain=needle", "scale=quick"]).eval_episodes == 1
    assert compose_cfg(["domain=needle"]).eval_episodes == 5


def test_checkpoint_interval_is_bookkeeping_and_zero_when_a_person_labels(compose_cfg):
    """The interval changes no result, so not the run's identity; a person's run checkpoints
    after every iteration whatever it says."""
    from shiv.app.run import checkpoint_interval

    cfg = compose_cfg(["domain=driving"])
    every = compose_cfg(["domain=driving", "checkpoint_every_s=0"])
    assert cfg.checkpoint_every_s == 30.0 and checkpoint_interval(cfg) == 30.0
    assert run_id(_root_=cfg) == run_id(_root_=every) and checkpoint_interval(every) == 0.0
    person = compose_cfg(["domain=driving", "supervisor=human"])
    assert checkpoint_interval(person) == 0.0


def test_partial_results_are_never_taken_for_a_finished_run(tmp_path):
    pd.DataFrame({"iteration": [0, 1], "config_hash": ["abc", "abc"]}).to_csv(
        tmp_path / "results.csv", index=False
    )
    assert finished_results(tmp_path, "abc") is None
    assert os.path.exists(tmp_path / "results.csv")
