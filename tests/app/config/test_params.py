"""One place per parameter: the schemas' defaults are the constructors', and a bad value is
refused by the library class's own check, which the config validation reports by key."""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np
import pytest
from hydra.utils import get_class

from shiv.app.config import METHOD_SCHEMAS, ConfigError, DomainConfig, KernelConfig
from shiv.app.validation import validate
from shiv.kernels import KernelEngine
from shiv.params import InvalidParameterError, check_int, check_real
from shiv.selectors import MMD, SHIV, NoveltyOCSVM, QueryByCommittee, RandomQuery


def _constructor_defaults(cls: type) -> dict[str, object]:
    return {
        name: p.default
        for name, p in inspect.signature(cls).parameters.items()
        if p.default is not inspect.Parameter.empty
    }


def _schema_defaults(schema: type) -> dict[str, object]:
    return {
        f.name: f.default
        for f in dataclasses.fields(schema)
        if f.default is not dataclasses.MISSING
    }


#: Schema keys whose null default means "derive it in the application" (documented there).
APP_DERIVED = {(KernelConfig, "approx_seed")}


def _schemas_and_classes() -> list[tuple[type, type]]:
    methods = [(schema, get_class(schema._target_)) for schema in METHOD_SCHEMAS.values()]
    return [*methods, (KernelConfig, KernelEngine)]


@pytest.mark.parametrize(("schema", "cls"), _schemas_and_classes(), ids=lambda x: x.__name__)
def test_every_schema_default_is_the_constructors(schema, cls):
    defaults = _constructor_defaults(cls)
    shared = set(_schema_defaults(schema)) & set(defaults)
    for name in shared:
        value = _schema_defaults(schema)[name]
        if isinstance(value, str) and value.startswith("${domain."):
            continue
        if (schema, name) in APP_DERIVED:
            assert value is None
            continue
        assert value == defaults[name], f"{schema.__name__}.{name} drifted from {cls.__name__}"
    assert shared or not defaults, f"{schema.__name__} shares no default with {cls.__name__}"


def test_a_null_approx_seed_follows_the_run_seed(compose_cfg):
    from shiv.app.builders import kernel_settings

    seeds = {s: kernel_settings(compose_cfg([f"seed={s}"]))["approx_seed"] for s in (0, 1)}
    assert seeds[0] != seeds[1]
    assert kernel_settings(compose_cfg(["seed=1"]))["approx_seed"] == seeds[1]
    fixed = kernel_settings(compose_cfg(["seed=1", "domain.kernel.approx_seed=7"]))
    assert fixed["approx_seed"] == 7


def test_the_domains_eps_defaults_to_shivs():
    assert _schema_defaults(DomainConfig)["eps"] == _constructor_defaults(SHIV)["eps"]


@pytest.mark.parametrize(
    "bad",
    [
        SHIV(sigma=True, sigma_r=1.0),
        SHIV(sigma=1.0, sigma_r=math.nan),
        SHIV(sigma=1.0, sigma_r=1.0, nu=math.inf),
        NoveltyOCSVM(sigma=1.0, nu=1.0001),
        MMD(sigma=-math.inf),
        QueryByCommittee(n_members=2.0),
        QueryByCommittee(subsample="all"),
        RandomQuery(counts=[True]),
        KernelEngine(approx_seed=-1),
        KernelEngine(min_scale=[[1.0]]),
    ],
    ids=repr,
)
def test_check_params_refuses_before_any_data(bad):
    with pytest.raises(InvalidParameterError) as err:
        bad.check_params()
    assert str(err.value).startswith(f"{err.value.name}=")
    assert err.value.allowed in str(err.value)


def test_good_parameters_pass_and_the_helpers_return_plain_numbers():
    for good in (SHIV(1, 2, nu=1), NoveltyOCSVM(0.5), MMD(3.0), QueryByCommittee(), KernelEngine()):
        good.check_params()
    assert RandomQuery(counts=[np.int64(3), 0]).check_params() is None
    assert type(check_real(np.float32(0.5), "x", low=0.0, high=1.0)) is float
    assert check_int(np.int64(4), "n", low=1) == 4
    with pytest.raises(InvalidParameterError, match=r"x=0 is not allowed: a finite number > 0"):
        check_real(0, "x", low=0.0)
    with pytest.raises(InvalidParameterError, match=r"in \[0, 1\)"):
        check_real(1.0, "x", low=0.0, high=1.0, closed="left")


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["method=qbc", "method.n_members=1"], "method.n_members"),
        (["method=qbc", "method.subsample=0"], "method.subsample"),
        (["method=mmd", "method.quantile=1.5"], "method.quantile"),
        (["method=novelty", "method.nu=0"], "method.nu"),
        (["method=random", "method.counts=[1,-1]"], "method.counts"),
        (["domain.eps=big"], "domain.eps"),
        (["domain.sigma_r=0"], "domain.sigma_r"),
        (["domain.kernel.min_scale=-1"], "domain.kernel.min_scale"),
        (["domain.kernel.dtype=int8"], "domain.kernel.dtype"),
        (["domain.kernel.approx_threshold=-1"], "domain.kernel.approx_threshold"),
    ],
)
def test_the_config_reports_the_classes_own_check_by_key(compose_cfg, overrides, key):
    cfg = compose_cfg(["domain=needle", *overrides])
    with pytest.raises(ConfigError) as err:
        validate(cfg)
    message = str(err.value)
    assert message.startswith(f"{key}=") and "is not allowed: " in message
    cause = err.value.__cause__
    assert isinstance(cause, InvalidParameterError) and message.endswith(cause.allowed)


def test_the_supervisor_schema_defaults_are_the_window_classes():
    """The labelling window needs pygame, so the schema cannot read these defaults at import;
    this test keeps the two copies equal instead."""
    pytest.importorskip("pygame")
    from shiv.app.config import SupervisorConfig
    from shiv.human.person import ScriptedPerson
    from shiv.human.supervisor import HumanDemonstrator, HumanSupervisor

    schema = _schema_defaults(SupervisorConfig)
    pairs = [
        ("replay_frames", HumanSupervisor, "replay_frames"),
        ("replay_fps", HumanSupervisor, "replay_fps"),
        ("demo_fps", HumanDemonstrator, "demo_fps"),
        ("person_input", ScriptedPerson, "device"),
    ]
    for key, cls, parameter in pairs:
        assert schema[key] == _constructor_defaults(cls)[parameter], f"supervisor.{key}"
