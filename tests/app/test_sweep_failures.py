"""One bad seed never sinks a sweep (issue 38): a job that fails is recorded with its one-line
error while the others finish, and the sweep exits non-zero naming the failed jobs."""

from __future__ import annotations

import csv
import textwrap
from pathlib import Path

import pytest

from shiv.app import job_failures

ENV_MODULE = '''
import gymnasium as gym
import numpy as np

from shiv.domains.base import ShivEnv


class FlakyEnv(ShivEnv):
    """A point on a line steered to 1, whose trial ``fail_at`` cannot be built."""

    control_type = "continuous"

    def __init__(self, trial_seed: int = 0, fail_at: int = -1) -> None:
        if trial_seed == fail_at:
            raise RuntimeError(f"trial {trial_seed} has no layout")
        self.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(1,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        self.x = np.zeros(1)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = np.array([-1.0 + self.np_random.normal(0.0, 0.2)])
        return self.x.copy(), {}

    def step(self, action):
        self.x = np.clip(self.x + 0.1 * np.clip(np.asarray(action, float), -1, 1), -10, 10)
        return self.x.copy(), 0.0, False, False, {}

    def expert_action(self):
        return np.clip(1.0 - self.x, -1.0, 1.0)

    def demo_action(self):
        return self.expert_action()

    def get_state(self):
        return self.x.copy()

    def set_state(self, state):
        self.x = np.array(state, dtype=float)

    def episode_cost(self):
        return float(abs(1.0 - self.x[0]))
'''

DOMAIN_YAML = """
# @package _global_
defaults:
  - /schema/domain/domain@domain
  - /schema/env/flaky@domain.env
  - override /policy: kernel_ridge
  - _self_

domain:
  name: flaky
  env:
    _target_: flaky_env.FlakyEnv
    fail_at: 1
  iterations: 2
  horizon: 15
  demo_episodes: 1
  demo_horizon: 15
  sigma: 1.0
  sigma_r: 1.0
  quick: {iterations: 2, horizon: 15, demo_episodes: 1, demo_horizon: 15}
"""


@pytest.fixture
def flaky_dir(tmp_path):
    folder = tmp_path / "mine"
    (folder / "domain").mkdir(parents=True)
    (folder / "flaky_env.py").write_text(textwrap.dedent(ENV_MODULE))
    (folder / "domain" / "flaky.yaml").write_text(DOMAIN_YAML)
    return folder


def _seed_of(path: Path) -> str:
    """The ``seed<N>`` folder a job's file is under."""
    return next(part for part in path.parts if part.startswith("seed"))


@pytest.mark.parametrize(
    "launcher",
    ["basic", pytest.param("joblib", marks=pytest.mark.slow)],  # joblib: ~20 s
)
def test_a_failed_job_is_recorded_the_others_finish_and_the_sweep_exits_non_zero(
    shiv_run, flaky_dir, tmp_path, launcher
):
    sweep = tmp_path / "sweep"
    args = ["-m", "--config-dir", str(flaky_dir), "domain=flaky", "method=dagger"]
    args += ["seed=0,1,2", f"hydra.sweep.dir={sweep}", "progress=false", "pictures=false"]
    if launcher == "joblib":
        args += ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]
    proc = shiv_run(*args)
    assert proc.returncode == job_failures.SWEEP_FAILED, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    finished = sorted(_seed_of(p) for p in sweep.rglob("results.csv"))
    assert finished == ["seed0", "seed2"]
    (error_file,) = sweep.rglob(job_failures.JOB_ERROR_FILE)
    assert _seed_of(error_file) == "seed1"
    first, overrides, _, *trace = error_file.read_text().splitlines()
    assert "RuntimeError: trial 1 has no layout" in first and "seed=1" in overrides
    assert any("Traceback" in line for line in trace)
    lines = [line for line in proc.stderr.splitlines() if line.startswith("shiv-run: ")]
    assert len(lines) == 2, proc.stderr[-3000:]
    assert "seed=1" in lines[0] and "RuntimeError: trial 1 has no layout" in lines[0]
    assert lines[1].startswith("shiv-run: 1 job of the sweep failed, the others finished")
    with (sweep / job_failures.FAILED_JOBS_FILE).open() as handle:
        rows = list(csv.DictReader(handle))
    assert [_seed_of(Path(r["job_dir"]) / "x") for r in rows] == ["seed1"]
    assert "sweep summary" in proc.stdout  # the sweep's own end still ran


def test_a_rerun_that_succeeds_forgets_the_old_failure(tmp_path):
    job = tmp_path / "sweep" / "dagger" / "seed1"
    job_failures.record_failure(job, ["seed=1"], RuntimeError("once"))
    assert job_failures.read_failures(tmp_path / "sweep")[0][2] == "RuntimeError: once"
    job_failures.clear_failure(job)
    assert job_failures.read_failures(tmp_path / "sweep") == []
