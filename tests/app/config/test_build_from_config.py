"""Every domain and every selector built from config as ``shiv-run`` builds them
(:mod:`shiv.app.run`), then fitted on the domain's own demonstrations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hydra.utils import get_class
from omegaconf import OmegaConf
from sklearn.base import is_classifier

from shiv import (
    MMD,
    SHIV,
    AskAlways,
    Confidence,
    EnsembleVariance,
    NearestNeighbourDistance,
    NoveltyOCSVM,
    QueryByCommittee,
    RandomQuery,
    SafetyClassifier,
)
from shiv.app.builders import build_env, build_policy, build_selector
from shiv.app.validation import validate
from shiv.domains.base import ShivEnv
from shiv.kernels import KernelEngine
from shiv.seeding import derive_seed
from shiv.supervisor import collect_demonstrations

CONF = Path(__file__).resolve().parents[3] / "conf"
DOMAINS = sorted(p.stem for p in (CONF / "domain").glob("*.yaml"))
METHODS = sorted(p.stem for p in (CONF / "method").glob("*.yaml"))

#: What each method config must build.
SELECTOR_CLASSES = {
    "confidence": Confidence,
    "dagger": AskAlways,
    "ensemble": EnsembleVariance,
    "knn": NearestNeighbourDistance,
    "mmd": MMD,
    "novelty": NoveltyOCSVM,
    "qbc": QueryByCommittee,
    "random": RandomQuery,
    "safedagger": SafetyClassifier,
    "shiv": SHIV,
    "shiv_code_b": SHIV,
}

#: Demonstration steps to fit every selector on: enough for the driving demonstrator to
#: steer both ways (its first 25 frames go straight, one class only).
DEMO_STEPS = 80


def test_every_method_config_has_a_selector_class():
    assert sorted(SELECTOR_CLASSES) == METHODS


@pytest.mark.parametrize("domain", DOMAINS)
def test_domain_builds_from_config(compose_cfg, domain):
    cfg = compose_cfg([f"domain={domain}", "seed=4"])
    env = build_env(cfg)
    assert type(env) is get_class(cfg.domain.env._target_)
    assert isinstance(env, ShivEnv) and env.trial_seed == 4
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.action_space.contains(env.expert_action())
    assert build_env(compose_cfg([f"domain={domain}", "seed=5"])).trial_seed == 5


@pytest.mark.parametrize("domain", DOMAINS)
def test_every_selector_builds_from_config_and_fits_the_domains_demonstrations(compose_cfg, domain):
    env = build_env(compose_cfg([f"domain={domain}", "seed=2"]))
    X0, U0 = collect_demonstrations(env, episodes=1, horizon=DEMO_STEPS, seed=2)
    for method in METHODS:
        overrides = [f"domain={domain}", f"method={method}", "seed=2"]
        if method == "random":
            overrides.append("method.rate=0.5")
        cfg = compose_cfg(overrides)
        policy = build_policy(cfg).fit(X0, U0)
        if method == "confidence" and not is_classifier(policy):
            continue  # validate() refuses it: a regressor has no decision boundary
        validate(cfg)
        selector = build_selector(cfg, env)
        assert type(selector) is SELECTOR_CLASSES[method], method
        params = selector.get_params()
        expected = OmegaConf.to_container(cfg.method, resolve=True)
        for key, value in expected.items():
            if key in params:
                assert params[key] == value, (method, key)
        if "engine" in params:
            assert isinstance(params["engine"], KernelEngine)
            np.testing.assert_array_equal(
                params["engine"].feature_weights, env.feature_weights, strict=True
            )
        if "random_state" in params:
            assert params["random_state"] == derive_seed(2, "selector")
        risky = selector.fit(X0, U0, policy).is_risky(X0)
        assert risky.dtype == bool and risky.shape == (len(X0),), method
        if method == "dagger":
            assert risky.all()
        if method == "random":
            assert risky.sum() == round(0.5 * len(X0))
