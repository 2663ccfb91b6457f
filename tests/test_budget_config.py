"""``method.budget`` from the command line: every selector takes it, random as its rate."""

from __future__ import annotations

from shiv.app.builders import make_selector
from shiv.app.validation import validate


def test_a_budget_alone_sizes_the_random_control(compose_cfg):
    cfg = compose_cfg(["domain=needle", "method=random", "method.budget=0.1"])
    validate(cfg)
    selector = make_selector(cfg.method, engine=None, seed=0)
    assert selector.rate == 0.1
    assert selector.counts is None


def test_a_random_rate_beside_a_budget_is_kept_and_the_budget_decides(compose_cfg):
    cfg = compose_cfg(["domain=needle", "method=random", "method.rate=0.3", "method.budget=0.1"])
    validate(cfg)
    assert make_selector(cfg.method, engine=None, seed=0).rate == 0.3


def test_a_budget_never_changes_another_selectors_parameters(compose_cfg):
    cfg = compose_cfg(["domain=needle", "method=novelty", "method.budget=0.1"])
    validate(cfg)
    selector = make_selector(cfg.method, engine=None, seed=0)
    assert "budget" not in selector.get_params()
    assert selector.get_params()["sigma"] == cfg.domain.sigma
