"""A selector is its class plus one YAML: the schema, the help text and the labels follow.

The proof is a selector that exists only as a class in this module and a YAML in a scratch
config directory: it composes, a mistyped key or a wrong type fails at compose time, a bad
value fails validation under its config key, and a quick needle run uses it.
"""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np
import pytest
from hydra.errors import ConfigCompositionException
from hydra.utils import get_class
from omegaconf import OmegaConf
from omegaconf.errors import ConfigKeyError, ValidationError

from shiv.app import config
from shiv.app.config import (
    METHOD_ONLY_KEYS,
    METHOD_SCHEMAS,
    RUN_SUPPLIED,
    ConfigError,
    config_options,
)
from shiv.app.validation import validate
from shiv.params import check_real, is_finite_number
from shiv.selectors.base import QuerySelector, check_states, check_training_data

COMPOSE_ERRORS = (ConfigCompositionException, ConfigKeyError, ValidationError)


class FarFromMean(QuerySelector):
    """Risky where a state is farther from D's mean than ``spread`` times the median."""

    flag_reasons = ("far",)
    flag_labels = ("far from the mean",)

    def __init__(self, spread: float = 1.5, random_state=None) -> None:
        self.spread = spread
        self.random_state = random_state

    def check_params(self) -> None:
        check_real(self.spread, "spread", low=0.0)

    def fit(self, X, U, policy) -> FarFromMean:
        self.check_params()
        X, _ = check_training_data(X, U, policy)
        self.mean_ = X.mean(axis=0)
        self.radius_ = float(self.spread) * float(np.median(np.linalg.norm(X - self.mean_, axis=1)))
        return self

    def is_risky(self, X) -> np.ndarray:
        self._check_fitted("mean_")
        X = check_states(X, "X", self.mean_.shape[0])
        return np.linalg.norm(X - self.mean_, axis=1) > self.radius_


TINY_YAML = f"""\
# A selector outside the package: the class above and this file, nothing else.
defaults:
  - /schema/method/far@_here_
  - _self_

_target_: {__name__}.FarFromMean
spread: 1.2
"""


@pytest.fixture
def far_selector(tmp_path, monkeypatch):
    """A config directory holding only ``method/far.yaml``; its schema registered."""
    monkeypatch.setitem(config.METHOD_SCHEMAS, "far", None)  # removed again after the test
    (tmp_path / "conf" / "method").mkdir(parents=True)
    (tmp_path / "conf" / "method" / "far.yaml").write_text(TINY_YAML)
    config.register_configs(method_dirs=[tmp_path / "conf" / "method"])
    return [f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "method=far"]


def test_a_selector_that_is_only_a_class_and_a_yaml_composes_validates_and_runs(
    compose_cfg, far_selector, tmp_path
):
    from shiv.app.run import run

    cfg = compose_cfg(
        [
            *far_selector,
            "domain=needle",
            "scale=quick",
            "pictures=false",
            "progress=false",
            f"output_dir={tmp_path / 'run'}",
        ]
    )
    assert cfg.method.spread == 1.2  # the YAML's deviation over the constructor's 1.5
    assert cfg.method.budget is None and cfg.method.match_dir is None
    validate(cfg)
    results = run(cfg)
    assert len(results) == cfg.iterations + 1
    assert (results["method.spread"] == 1.2).all()
    assert results["n_queried"].iloc[1:].sum() > 0
    assert "flag_far" in results.columns


def test_the_new_selectors_typos_wrong_types_and_bad_values_fail_early(compose_cfg, far_selector):
    with pytest.raises(COMPOSE_ERRORS):
        compose_cfg([*far_selector, "method.sprad=2"])
    with pytest.raises(COMPOSE_ERRORS):
        compose_cfg([*far_selector, "method.spread=wide"])
    with pytest.raises(COMPOSE_ERRORS):  # supplied by the run, not a config key
        compose_cfg([*far_selector, "method.random_state=3"])
    with pytest.raises(ConfigError, match=r"^method\.spread=-1"):
        validate(compose_cfg([*far_selector, "method.spread=-1"]))


def test_a_method_yaml_without_a_target_is_refused_by_name(tmp_path):
    (tmp_path / "nameless.yaml").write_text("defaults:\n  - _self_\nspread: 1\n")
    with pytest.raises(ConfigError, match=r"nameless\.yaml has no _target_"):
        config.method_schemas(tmp_path)


@pytest.mark.parametrize("name", sorted(METHOD_SCHEMAS))
def test_each_method_schema_is_its_constructor_plus_the_application_keys(name):
    schema = METHOD_SCHEMAS[name]
    cls = get_class(schema._target_)
    parameters = [
        p
        for p in inspect.signature(cls.__init__).parameters.values()
        if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]
    # budget (RandomQuery's) is one of the application's keys: it stays last, once.
    expected = [p.name for p in parameters if p.name not in (*RUN_SUPPLIED, *METHOD_ONLY_KEYS)]
    fields = [f.name for f in dataclasses.fields(schema)]
    assert fields == ["_target_", "name", *expected, "match_dir", "budget"]
    assert set(METHOD_ONLY_KEYS) <= set(fields)
    for p in parameters:
        if p.name in expected and p.name not in config.DOMAIN_DEFAULTS:
            default = next(f for f in dataclasses.fields(schema) if f.name == p.name).default
            want = p.default if p.default is not inspect.Parameter.empty else "???"
            assert default == want


@pytest.mark.parametrize("name", sorted(METHOD_SCHEMAS))
def test_every_selector_labels_each_of_its_flag_reasons(name):
    cls = get_class(METHOD_SCHEMAS[name]._target_)
    assert len(cls.flag_labels) == len(cls.flag_reasons)
    assert all(isinstance(label, str) and label for label in cls.flag_labels)


def test_the_query_selection_figure_reads_its_labels_from_the_classes():
    from shiv.experiments.artifacts.query_selection import FLAG_LABELS

    assert FLAG_LABELS["flag_outside_g_s"] == "outside g_s only"
    assert FLAG_LABELS["flag_disagree"] == "committee disagrees"
    assert FLAG_LABELS["flag_random"] == "at random"


def test_fig6_lists_its_selectors_in_one_place(compose_cfg):
    from shiv.app.query_selection import FIG6_SELECTORS
    from shiv.experiments.registry import BY_NAME

    assert list(BY_NAME["fig6_query_selection"].selectors) == list(FIG6_SELECTORS)
    assert list(compose_cfg([]).query_selection.methods) == list(FIG6_SELECTORS)


@pytest.mark.parametrize("group", ["domain", "method", "policy", "scale", "sweep"])
def test_the_help_lists_every_option_of_a_group(compose_cfg, group):
    template = compose_cfg([], hydra_cfg=True).hydra.help.template
    line = next(t for t in template.splitlines() if t.split()[:1] == [group])
    assert config_options(group) in line
    for option in config_options(group).split(" | "):
        assert (config.resources.files("shiv.conf") / group / f"{option}.yaml").is_file()


@pytest.mark.parametrize("key", ["sigma", "sigma_r"])
def test_a_bandwidth_may_be_auto_but_no_other_string(compose_cfg, key):
    validate(compose_cfg(["method=shiv", f"method.{key}=auto"]))
    with pytest.raises(ConfigError, match=rf"^method\.{key}='wide'.*'auto'"):
        validate(compose_cfg(["method=shiv", f"method.{key}=wide"]))


def test_auto_does_not_hide_another_bad_value(compose_cfg):
    with pytest.raises(ConfigError, match=r"^method\.nu="):
        validate(compose_cfg(["method=shiv", "method.sigma=auto", "method.nu=2"]))


@pytest.mark.parametrize("method", ["shiv", "dagger", "random"])
@pytest.mark.parametrize("budget", [0.25, 1, None])
def test_every_method_takes_a_budget(compose_cfg, method, budget):
    extra = ["method.rate=0.3"] if method == "random" else []
    value = "null" if budget is None else budget
    cfg = compose_cfg([f"method={method}", f"method.budget={value}", *extra])
    validate(cfg)
    assert cfg.method.budget == budget


@pytest.mark.parametrize("budget", ["0", "1.5", "-0.1", "nan", "inf"])
def test_a_budget_outside_zero_one_is_refused_before_any_work(compose_cfg, budget):
    with pytest.raises(ConfigError, match=r"^method\.budget=(nan|inf|.*\(0, 1\])"):
        validate(compose_cfg(["method=shiv", f"method.budget={budget}"]))


def test_a_budget_is_never_passed_to_the_selector(compose_cfg):
    from shiv.app.builders import make_selector

    cfg = compose_cfg(["method=shiv", "method.budget=0.5"])
    selector = make_selector(cfg.method, None, 0)
    assert "budget" not in selector.get_params()


def test_match_dir_belongs_to_a_selector_with_query_counts(compose_cfg):
    with pytest.raises(ConfigError, match=r"^method\.match_dir='runs'.*method=random"):
        validate(compose_cfg(["method=shiv", "method.match_dir=runs"]))


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (1, True),
        (0.5, True),
        (np.float32(2.0), True),
        (np.int64(3), True),
        (True, False),
        (math.nan, False),
        (math.inf, False),
        ("1", False),
        (None, False),
    ],
)
def test_is_finite_number_has_one_meaning(value, expected):
    assert is_finite_number(value) is expected


def test_the_schema_of_a_method_is_registered_for_composition(compose_cfg):
    cfg = compose_cfg(["method=qbc"])
    assert OmegaConf.get_type(cfg.method).__name__ == "QueryByCommitteeConfig"


@pytest.mark.parametrize("domain", sorted(config.DOMAIN_TARGETS))
def test_a_domain_yaml_repeats_no_constructor_default(domain):
    env = OmegaConf.load(config.resources.files("shiv.conf") / "domain" / f"{domain}.yaml")
    given = OmegaConf.to_container(env.domain.env, resolve=False)
    parameters = inspect.signature(get_class(given["_target_"])).parameters
    repeated = [k for k, v in given.items() if k in parameters and parameters[k].default == v]
    assert repeated == []


@pytest.mark.parametrize("domain", sorted(config.DOMAIN_TARGETS))
def test_every_environment_parameter_is_a_config_key_with_its_default(compose_cfg, domain):
    cfg = compose_cfg([f"domain={domain}"])
    parameters = inspect.signature(get_class(cfg.domain.env._target_)).parameters
    assert set(cfg.domain.env) == {"_target_", *parameters} - set(config.ENV_RUN_SUPPLIED)
    with pytest.raises(COMPOSE_ERRORS):
        compose_cfg([f"domain={domain}", "domain.env.no_such_parameter=1"])


def test_the_domains_declare_their_human_ui():
    from shiv.human import human_ui_name

    assert config.human_domains() == ("driving", "grasping")
    assert human_ui_name(get_class(config.DOMAIN_TARGETS["driving"])) == "shiv.human.ui.DrivingUI"
    assert human_ui_name(get_class(config.DOMAIN_TARGETS["needle"])) is None


def test_a_domain_without_a_human_ui_refuses_a_person(compose_cfg):
    with pytest.raises(ConfigError, match="driving and grasping only; domain=needle"):
        validate(compose_cfg(["domain=needle", "supervisor=human", "supervisor.person=scripted"]))


def test_the_bookkeeping_keys_are_one_list(compose_cfg):
    from shiv.app import results, run_identity

    assert results.BOOKKEEPING is config.BOOKKEEPING
    assert run_identity.BOOKKEEPING is config.BOOKKEEPING
    hydra = compose_cfg(["supervisor=human"], hydra_cfg=True).hydra
    assert list(hydra.job.config.override_dirname.exclude_keys) == list(config.BOOKKEEPING)
