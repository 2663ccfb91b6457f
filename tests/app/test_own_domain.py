"""Your environment on the command line (issue 38): a domain YAML and its module in a
directory given with --config-dir, trial_seed optional, and the equal-budget sweep of any
domain ending with its table."""

from __future__ import annotations

import logging
import textwrap
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from shiv.app.config import ConfigError
from shiv.app.methods import budget_methods, fitting_methods_text, methods_that_fit
from shiv.app.user_configs import config_dirs, register_user_configs

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_example_domain_runs_from_the_command_line(shiv_run, tmp_path):
    proc = shiv_run("--config-dir", str(EXAMPLES), "domain=point_reach", "scale=quick")
    assert proc.returncode == 0, proc.stderr[-3000:]
    (results,) = (tmp_path / "outputs" / "runs" / "point_reach").rglob("results.csv")
    frame = pd.read_csv(results)
    assert (frame["domain"] == "point_reach").all() and len(frame) == 4
    assert frame["states_labeled"].iloc[-1] > 0


def test_a_mistyped_key_of_your_environment_fails_when_composed(shiv_run):
    proc = shiv_run("--config-dir", str(EXAMPLES), "domain=point_reach", "domain.env.start_nois=1")
    assert proc.returncode == 2
    assert "domain.env.start_nois is not a key of domain.env" in proc.stderr
    assert "start_noise" in proc.stderr and "Traceback" not in proc.stderr


ENV_MODULE = '''
import gymnasium as gym
import numpy as np

from shiv.domains.base import ShivEnv


class LineEnv(ShivEnv):
    """x <- x + 0.1 u on a line; the expert heads for 1. No trial_seed: one trial only."""

    control_type = "continuous"

    def __init__(self, start: float = -1.0) -> None:
        self.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(1,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        self.start = start
        self.x = np.array([start])

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = np.array([self.start + self.np_random.normal(0.0, 0.2)])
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


class NotAShivEnv:
    def __init__(self, trial_seed: int = 0) -> None:
        self.trial_seed = trial_seed
'''

DOMAIN_YAML = """
# @package _global_
defaults:
  - /schema/domain/domain@domain
  - /schema/env/{name}@domain.env
  - override /policy: kernel_ridge
  - _self_

domain:
  name: {name}
  env:
    _target_: line_env.{cls}
  iterations: 3
  horizon: 20
  demo_episodes: 1
  demo_horizon: 20
  sigma: 1.0
  sigma_r: 1.0
  quick: {{iterations: 2, horizon: 15, demo_episodes: 1, demo_horizon: 15}}
"""


@pytest.fixture
def own_dir(tmp_path, monkeypatch):
    """A config directory of one's own: line_env.py and domain/{line,broken}.yaml."""
    folder = tmp_path / "mine"
    (folder / "domain").mkdir(parents=True)
    (folder / "line_env.py").write_text(textwrap.dedent(ENV_MODULE))
    for name, cls in (("line", "LineEnv"), ("broken", "NotAShivEnv")):
        (folder / "domain" / f"{name}.yaml").write_text(DOMAIN_YAML.format(name=name, cls=cls))
    monkeypatch.setattr("sys.path", list(__import__("sys").path))
    monkeypatch.setenv("PYTHONPATH", "")
    return folder


def test_an_environment_without_trial_seed_runs_and_the_log_says_so(
    compose_cfg, own_dir, tmp_path, caplog
):
    from shiv.app.run import run

    assert register_user_configs(["--config-dir", str(own_dir), "domain=line"]) is None
    cfg = compose_cfg(
        [f"hydra.searchpath=[file://{own_dir}]", "domain=line", "scale=quick", "progress=false"]
    )
    with caplog.at_level(logging.INFO, logger="shiv.app.builders"):
        results = run(cfg, output_dir=tmp_path / "run")
    assert len(results) == 3
    assert "line_env.LineEnv takes no trial_seed: every seed runs the same trial" in caplog.text


def test_an_environment_without_shivs_methods_is_one_line_naming_it(compose_cfg, own_dir, tmp_path):
    from shiv.app.builders import build_env

    register_user_configs(["--config-dir", str(own_dir)])
    cfg = compose_cfg([f"hydra.searchpath=[file://{own_dir}]", "domain=broken"])
    with pytest.raises(ConfigError, match=r"domain.env._target_='line_env.NotAShivEnv' is not "):
        build_env(cfg)


def test_a_chosen_domain_whose_module_is_missing_is_one_line(tmp_path):
    (tmp_path / "domain").mkdir()
    (tmp_path / "domain" / "gone.yaml").write_text(
        DOMAIN_YAML.format(name="gone", cls="X").replace("line_env", "no_such_module")
    )
    problem = register_user_configs(["-cd", str(tmp_path), "domain=gone"])
    assert problem.startswith("domain=gone (")
    assert "'no_such_module.X' cannot be imported (ModuleNotFoundError" in problem
    assert register_user_configs(["-cd", str(tmp_path), "domain=needle"]) is None


def test_config_dirs_come_from_every_way_hydra_takes_them(tmp_path):
    a, b, c = (tmp_path / n for n in "abc")
    for folder in (a, b, c):
        folder.mkdir()
    argv = ["-cd", str(a), f"--config-dir={b}", f"hydra.searchpath=[file://{c},pkg://x]"]
    assert config_dirs(argv) == [a, b, c]
    assert config_dirs(["--config-dir", str(tmp_path / "missing")]) == []


def test_the_methods_that_fit_each_kind_of_policy():
    from shiv.app.config import METHOD_SCHEMAS as ALL

    regressor, classifier = methods_that_fit("regressor", ALL), methods_that_fit("classifier", ALL)
    assert "confidence" not in regressor and set(classifier) - set(regressor) == {"confidence"}
    assert len(regressor) == 10
    assert fitting_methods_text("regressor", ALL).endswith("shiv or shiv_code_b")
    assert budget_methods("regressor", ALL).split(",")[0] == "random"
    at_a_budget = budget_methods("classifier", ALL).split(",")
    assert "dagger" not in at_a_budget and "confidence" in at_a_budget


@pytest.mark.parametrize(("domain", "confidence"), [("driving", True), ("needle", False)])
def test_the_budget_sweep_of_a_domain_sweeps_the_methods_that_fit_it(
    compose_cfg, domain, confidence
):
    from shiv.app.config import METHOD_SCHEMAS
    from shiv.app.methods import register_resolvers

    register_resolvers(METHOD_SCHEMAS)
    cfg = compose_cfg(["sweep=budget", f"domain={domain}"], hydra_cfg=True)
    params = OmegaConf.to_container(cfg.hydra.sweeper.params, resolve=True)
    assert ("confidence" in params["method"].split(",")) == confidence
    assert params["method.budget"] == "0.05,0.15,0.4"


def test_the_budget_sweep_of_your_domain_ends_with_its_table(shiv_run, tmp_path):
    sweep = tmp_path / "sweep"
    proc = shiv_run(
        "-m",
        "--config-dir",
        str(EXAMPLES),
        "sweep=budget",
        "domain=point_reach",
        "scale=quick",
        "method=random,shiv",
        "method.budget=0.4",
        "seed=0,1",
        f"hydra.sweep.dir={sweep}",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "equal budgets on point_reach (2 seeds" in proc.stdout
    (row,) = [line for line in proc.stdout.splitlines() if line.startswith("shiv ")]
    assert "40 %" in row and "[" in row
    versus = pd.read_csv(sweep / "budget_point_reach_vs_random.csv")
    assert versus[["selector", "budget"]].values.tolist() == [["shiv", 0.4]]
    assert (sweep / "budget_point_reach.png").is_file()
