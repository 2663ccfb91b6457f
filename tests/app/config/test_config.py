"""Every config option composes, per-domain defaults apply, bad values fail at compose time."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ConfigKeyError, ValidationError

from shiv.app.builders import make_selector
from shiv.app.config import ConfigError
from shiv.app.validation import validate

CONF = Path(__file__).resolve().parents[3] / "conf"


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF / group).glob("*.yaml"))


def test_groups_have_the_documented_options():
    assert options("domain") == ["driving", "grasping", "needle"]
    assert options("policy") == ["gram_linear_svm", "kernel_ridge", "linear_svm"]
    assert options("method") == [
        "confidence",
        "dagger",
        "ensemble",
        "knn",
        "mmd",
        "novelty",
        "qbc",
        "random",
        "safedagger",
        "shiv",
        "shiv_code_b",
    ]
    assert options("scale") == ["long", "paper", "quick"]
    assert "none" in options("sweep")


@pytest.mark.parametrize("domain", options("domain"))
@pytest.mark.parametrize("method", options("method"))
@pytest.mark.parametrize("scale", options("scale"))
def test_every_domain_method_scale_composes(compose_cfg, domain, method, scale):
    cfg = compose_cfg([f"domain={domain}", f"method={method}", f"scale={scale}"])
    if method == "confidence" and cfg.policy.kind == "regressor":
        with pytest.raises(ConfigError, match="classifier"):
            validate(cfg)
    elif method == "random":
        with pytest.raises(ConfigError, match="method.rate"):
            validate(cfg)
        validate(compose_cfg([f"domain={domain}", "method=random", "method.rate=0.3"]))
    else:
        validate(cfg)
        assert cfg.method.name == method
        assert cfg.iterations >= 1


@pytest.mark.parametrize("policy", options("policy"))
def test_every_policy_composes(compose_cfg, policy):
    kind = compose_cfg([f"policy={policy}"]).policy.kind
    domain = "driving" if kind == "classifier" else "needle"  # the controls it can learn
    cfg = compose_cfg([f"domain={domain}", f"policy={policy}", "method=dagger"])
    validate(cfg)
    assert cfg.policy.name == policy


@pytest.mark.parametrize("sweep", options("sweep"))
def test_every_sweep_composes(compose_cfg, sweep):
    cfg = compose_cfg([f"sweep={sweep}"], hydra_cfg=True)
    validate(cfg)
    if sweep != "none":
        assert cfg.hydra.sweeper.params, f"sweep={sweep} sweeps nothing"


def test_shiv_code_b_is_shiv_with_the_authors_carve_out(compose_cfg):
    code_b = compose_cfg(["domain=needle", "method=shiv_code_b", "method.budget=0.15"])
    validate(code_b)
    shiv = compose_cfg(["domain=needle", "method=shiv"])
    assert (code_b.method.name, code_b.method.carve_out, code_b.method.budget) == (
        "shiv_code_b",
        "last_state",
        0.15,
    )
    assert code_b.method._target_ == shiv.method._target_ and shiv.method.carve_out == "eq4"
    assert (code_b.method.sigma, code_b.method.eps) == (shiv.method.sigma, shiv.method.eps)


def test_needle_shiv_uses_the_paper_parameters(compose_cfg):
    cfg = compose_cfg(["domain=needle", "method=shiv"])
    assert (cfg.method.sigma, cfg.method.sigma_r, cfg.method.nu, cfg.method.nu_r) == (
        2.0,
        1.0,
        0.1,
        1e-3,
    )
    assert cfg.policy.name == "kernel_ridge"
    assert cfg.iterations == 20
    assert cfg.demo_episodes * cfg.demo_horizon == 240


def test_domain_chooses_its_policy_but_the_command_line_wins(compose_cfg):
    assert compose_cfg(["domain=driving"]).policy.name == "linear_svm"
    assert compose_cfg(["domain=grasping"]).policy.name == "kernel_ridge"
    assert compose_cfg(["domain=driving", "policy=kernel_ridge"]).policy.name == "kernel_ridge"


def test_quick_scale_shrinks_and_explicit_values_win(compose_cfg):
    paper = compose_cfg(["domain=needle"])
    quick = compose_cfg(["domain=needle", "scale=quick"])
    assert quick.iterations < paper.iterations and quick.horizon < paper.horizon
    assert compose_cfg(["domain=needle", "scale=quick", "iterations=5"]).iterations == 5


def test_method_override_replaces_domain_default(compose_cfg):
    cfg = compose_cfg(["domain=driving", "method=shiv", "method.sigma=50"])
    assert cfg.method.sigma == 50 and cfg.method.sigma_r == 200


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("method.sigma=-1", "method.sigma"),
        ("method.sigma_r=0", "method.sigma_r"),
        ("method.nu=1.5", "method.nu"),
        ("method.nu=0", "method.nu"),
        ("method.nu_r=2", "method.nu_r"),
        ("iterations=0", "iterations"),
        ("horizon=-3", "horizon"),
        ("eval_iterations=middle", "eval_iterations"),
    ],
)
def test_out_of_range_values_name_key_and_range(compose_cfg, override, key):
    cfg = compose_cfg(["domain=needle", "method=shiv", override])
    with pytest.raises(ConfigError) as err:
        validate(cfg)
    assert str(err.value).startswith(f"{key}=")
    assert "allowed" in str(err.value)


@pytest.mark.parametrize(
    "override", ["seed=abc", "iterations=many", "method.nu=wide", "domain=nope"]
)
def test_wrong_types_and_unknown_options_fail_to_compose(compose_cfg, override):
    with pytest.raises((ConfigCompositionException, ValidationError)):
        compose_cfg(["method=shiv", override])


def test_unknown_keys_fail_to_compose(compose_cfg):
    with pytest.raises((ConfigCompositionException, ConfigKeyError, ValidationError)):
        compose_cfg(["method=shiv", "method.sigmaa=3"])


def test_dagger_has_no_bandwidth(compose_cfg):
    with pytest.raises((ConfigCompositionException, ConfigKeyError, ValidationError)):
        compose_cfg(["method=dagger", "method.sigma=3"])


def test_a_policy_with_an_unset_random_state_gets_one_from_the_run_seed(compose_cfg):
    from shiv.app.builders import build_policy

    first = build_policy(compose_cfg(["domain=driving", "policy=linear_svm", "seed=3"]))
    again = build_policy(compose_cfg(["domain=driving", "policy=linear_svm", "seed=3"]))
    other = build_policy(compose_cfg(["domain=driving", "policy=linear_svm", "seed=4"]))
    assert first.random_state is not None and first.random_state == again.random_state
    assert other.random_state != first.random_state


# --- domain.kernel's approximate path ----------------------------------------------------
def test_kernel_config_approx_is_validated(compose_cfg):
    cfg = compose_cfg(["domain=driving", "domain.kernel.approx=nystroem"])
    validate(cfg)
    assert cfg.domain.kernel.n_components == 500
    for override, key in (
        ("domain.kernel.approx=exactish", "domain.kernel.approx"),
        ("domain.kernel.n_components=0", "domain.kernel.n_components"),
    ):
        with pytest.raises(ConfigError, match=key):
            validate(compose_cfg(["domain=driving", override]))


# --- method.budget: every selector takes it, random as its rate --------------------------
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


@pytest.mark.parametrize(
    ("sweep", "method", "audit", "evaluated"),
    [
        ("fig3_driving", "shiv", True, "all"),
        ("fig3_driving", "dagger", False, "all"),
        ("fig4_grasping", "random", False, "all"),
        ("fig5_needle", "shiv", True, "all"),
        ("budget_needle", "shiv", False, "all"),
        ("budget_driving", "random", False, "all"),
        ("table1_sigma_sensitivity", "shiv", False, "ends"),
        ("sigma_procedure", "shiv", False, "ends"),
    ],
)
def test_each_sweep_computes_what_its_artifact_reads(compose_cfg, sweep, method, audit, evaluated):
    """studies/evaluation_cuts.py, rule 1: the audit only where an artifact reads it (SHIV's
    runs of Fig. 3-5), every iteration evaluated but in Table I and the sigma procedure."""
    rate = ["method.rate=0.1"] if method == "random" else []
    cfg = compose_cfg([f"sweep={sweep}", f"method={method}", "seed=5000", *rate])
    validate(cfg)
    assert cfg.audit is audit
    assert cfg.eval_iterations == evaluated


def test_a_single_run_evaluates_and_audits_everything_by_default(compose_cfg):
    cfg = compose_cfg(["domain=driving", "method=dagger"])
    assert cfg.audit is True and cfg.eval_iterations == "all"


def test_the_apps_eval_iterations_are_the_learners():
    from shiv.app.config import EVAL_ITERATIONS
    from shiv.learner import EVAL_ITERATIONS as LEARNER

    assert EVAL_ITERATIONS == LEARNER
