"""Value checks the schemas' types cannot express, made before any work is done.

:func:`validate` builds the selector of ``method`` and the kernel engine of
``domain.kernel`` and lets their own ``check_params()`` speak (a bandwidth > 0, nu in
(0, 1], ...), reporting the value under its config key. What only the application knows
(sizes, seeds, oracles, which keys a group has, a classifier policy for the confidence
selector, a policy that fits the domain's controls) is checked here. Every refusal is a
:class:`shiv.app.config.ConfigError` naming the key, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

from hydra.utils import get_class
from omegaconf import DictConfig, OmegaConf

from shiv.app.builders import kernel_settings, selector_kwargs
from shiv.app.config import (
    AUTO,
    AUTO_KEYS,
    CONTROL_TYPE_OF_KIND,
    EVAL_ITERATIONS,
    EXPERIMENTS,
    METHOD_SCHEMAS,
    ORACLES,
    ConfigError,
    DomainConfig,
    KernelConfig,
    constructor_keys,
    human_domains,
    packaged_policies,
)
from shiv.app.methods import fitting_methods_text
from shiv.app.signatures import SHIV, KernelEngine
from shiv.params import InvalidParameterError, is_finite_number
from shiv.rounds import STORAGE_DTYPES


def _require(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")


def _validate_sizes(prefix: str, sizes: Any) -> None:
    for key in ("iterations", "horizon", "demo_episodes", "demo_horizon"):
        value = sizes[key]
        _require(isinstance(value, int) and value >= 1, f"{prefix}{key}", value, "an integer >= 1")


def _schema_fields(schema: type) -> set[str]:
    return {f.name for f in dataclasses.fields(schema)}


def _check_known_keys(node: Any, allowed: set[str], prefix: str) -> None:
    for key in node:
        _require(
            key in allowed,
            f"{prefix}{key}",
            node[key],
            f"not a key of {prefix.rstrip('.')}; its keys are {sorted(allowed)}",
        )


def _check_finite(node: Any, prefix: str) -> None:
    """Every number in ``node`` (a resolved container) is finite."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        name = f"{prefix}{key}" if isinstance(node, dict) else f"{prefix.rstrip('.')}[{key}]"
        if isinstance(value, (dict, list)):
            _check_finite(value, f"{name}.")
        elif isinstance(value, float):
            _require(math.isfinite(value), name, value, "a finite number")


def _validate_oracles(cfg: DictConfig) -> None:
    """supervisor=human / demonstrator=human: a domain a person can do, and a window here."""
    sup = cfg.supervisor
    _require(sup.name in ORACLES, "supervisor", sup.name, f"one of {ORACLES}")
    _require(cfg.demonstrator in ORACLES, "demonstrator", cfg.demonstrator, f"one of {ORACLES}")
    _require(
        isinstance(sup.replay_frames, int) and sup.replay_frames >= 0,
        "supervisor.replay_frames",
        sup.replay_frames,
        "an integer >= 0",
    )
    for key in ("replay_fps", "demo_fps"):
        _require(
            is_finite_number(sup[key]) and sup[key] > 0, f"supervisor.{key}", sup[key], "a rate > 0"
        )
    _require(
        sup.person in (None, "scripted"), "supervisor.person", sup.person, "null or 'scripted'"
    )
    _require(
        sup.person_input in ("keys", "gamepad"),
        "supervisor.person_input",
        sup.person_input,
        "'keys' or 'gamepad'",
    )
    _require(
        is_finite_number(sup.person_delay_s) and sup.person_delay_s >= 0,
        "supervisor.person_delay_s",
        sup.person_delay_s,
        "seconds >= 0",
    )
    humans = [k for k in ("supervisor", "demonstrator") if _oracle_name(cfg, k) == "human"]
    if not humans:
        return
    who = humans[0]
    from shiv.human import human_ui_name

    able = human_domains()
    _require(
        human_ui_name(get_class(cfg.domain.env._target_)) is not None,
        who,
        "human",
        f"a person can supervise and demonstrate {' and '.join(able)} only; domain="
        f"{cfg.domain.name} keeps its scripted supervisor and demonstrator (choose "
        f"domain={' or '.join(able)}, or {who}=scripted)",
    )
    _require(
        cfg.experiment == "learn",
        who,
        "human",
        f"experiment={cfg.experiment} scores a single roll-out with the scripted supervisor "
        "(use experiment=learn)",
    )
    from shiv.human import availability_problem

    if (problem := availability_problem()) is not None:
        raise ConfigError(f"{who}=human: {problem}")


def _oracle_name(cfg: DictConfig, key: str) -> str:
    return cfg.supervisor.name if key == "supervisor" else cfg.demonstrator


def _validate_method_only_keys(method: DictConfig) -> None:
    """``method.budget``: null or a share in (0, 1]; ``method.match_dir``: only for a
    selector whose query counts can be given (a ``counts`` parameter)."""
    budget = method.get("budget")
    _require(
        budget is None or (is_finite_number(budget) and 0 < budget <= 1),
        "method.budget",
        budget,
        "null (the selector's own rule) or a share of each roll-out in (0, 1]",
    )
    if method.get("match_dir") is not None and method.get("name") in METHOD_SCHEMAS:
        _require(
            "counts" in _schema_fields(METHOD_SCHEMAS[method.name]),
            "method.match_dir",
            method.match_dir,
            f"method={method.name} takes no query counts to match (method=random does)",
        )


def _check_params(build: Callable[[], Any], prefix: str) -> None:
    """Build a library object from config values and let its ``check_params()`` speak.

    The object's :class:`InvalidParameterError` names its parameter; the ConfigError names
    the config key (``prefix`` + parameter), the value and what the class allows. Building
    only stores the values (scikit-learn's convention), so this costs nothing.
    """
    try:
        build().check_params()
    except InvalidParameterError as err:
        key = f"{prefix}{err.name}"
        raise ConfigError(f"{key}={err.value!r} is not allowed: {err.allowed}") from err


def validate(cfg: DictConfig) -> None:
    """Check value ranges the schemas' types cannot express; raise :class:`ConfigError`.

    Resolves every interpolation, so it also reports a method key that points at a domain
    value the domain does not define.
    """
    _validate_sizes("", cfg)
    for group in ("domain", "policy", "method", "scale"):
        _check_finite(OmegaConf.to_container(cfg[group], resolve=True), f"{group}.")
    _check_known_keys(cfg.domain, _schema_fields(DomainConfig), "domain.")
    _check_known_keys(cfg.domain.kernel, _schema_fields(KernelConfig), "domain.kernel.")
    if "_target_" in cfg.domain.env:
        env_keys = constructor_keys(cfg.domain.env._target_)
        if env_keys is not None:
            given = {k for k in cfg.domain.env if k != "_target_"}
            _check_known_keys(
                {k: cfg.domain.env[k] for k in given},
                env_keys | given & {"trial_seed"},
                "domain.env.",
            )
    if cfg.method.get("name") in METHOD_SCHEMAS:
        _check_known_keys(cfg.method, _schema_fields(METHOD_SCHEMAS[cfg.method.name]), "method.")
    _require(
        isinstance(cfg.domain.supervisor_episodes, int) and cfg.domain.supervisor_episodes >= 1,
        "domain.supervisor_episodes",
        cfg.domain.supervisor_episodes,
        "an integer >= 1 (C_sup is the mean over these roll-outs)",
    )
    _check_params(
        lambda: SHIV(sigma=cfg.domain.sigma, sigma_r=cfg.domain.sigma_r, eps=cfg.domain.eps),
        "domain.",
    )
    _require(cfg.experiment in EXPERIMENTS, "experiment", cfg.experiment, f"one of {EXPERIMENTS}")
    _validate_oracles(cfg)
    for name in cfg.query_selection.methods:
        _require(
            name in METHOD_SCHEMAS and name != "random",
            "query_selection.methods",
            name,
            f"selector names from {sorted(set(METHOD_SCHEMAS) - {'random'})} (the random "
            "control of Fig. 6 is computed from each selector's query rate)",
        )
    _require(cfg.seed >= 0, "seed", cfg.seed, "an integer >= 0")
    _require(
        cfg.get("cache_dir") is None or str(cfg.cache_dir).strip() != "",
        "cache_dir",
        cfg.get("cache_dir"),
        "null (no cache) or a directory path",
    )
    _require(
        isinstance(cfg.checkpoint_every_s, (int, float)) and 0 <= cfg.checkpoint_every_s < math.inf,
        "checkpoint_every_s",
        cfg.checkpoint_every_s,
        "a number of seconds >= 0 (0: a checkpoint after every iteration)",
    )
    _require(
        isinstance(cfg.eval_episodes, int) and cfg.eval_episodes >= 1,
        "eval_episodes",
        cfg.eval_episodes,
        "an integer >= 1 (evaluation episodes per iteration)",
    )
    _require(
        cfg.eval_iterations in EVAL_ITERATIONS,
        "eval_iterations",
        cfg.eval_iterations,
        f"one of {EVAL_ITERATIONS} (every iteration's policy evaluated, or iteration 0's and "
        "the last one's)",
    )
    _require(
        isinstance(cfg.audit, bool), "audit", cfg.audit, "true or false (audit every roll-out)"
    )
    _require(
        cfg.eval_horizon is None or (isinstance(cfg.eval_horizon, int) and cfg.eval_horizon >= 1),
        "eval_horizon",
        cfg.eval_horizon,
        "null (the run's horizon) or an integer >= 1",
    )
    _check_params(lambda: KernelEngine(**kernel_settings(cfg)), "domain.kernel.")
    _require(
        cfg.scale.d_dtype in STORAGE_DTYPES,
        "scale.d_dtype",
        cfg.scale.d_dtype,
        f"one of {STORAGE_DTYPES}",
    )
    method = cfg.method
    if method.name == "random":
        given = [k for k in ("rate", "counts", "match_dir") if method.get(k) is not None]
        if not given and method.get("budget") is not None:
            given = ["budget"]
        _require(
            len(given) == 1,
            "method",
            "random",
            "exactly one of method.rate (a share in (0, 1]), method.counts (queries per "
            "iteration) or method.match_dir (runs to match), or method.budget alone (the "
            f"share asked); given: {given or 'none'}",
        )
    _validate_method_only_keys(method)
    if method.name in METHOD_SCHEMAS and method.get("match_dir") is None:
        kwargs = check_auto(cfg, selector_kwargs(method))
        _check_params(lambda: get_class(method._target_)(**kwargs), "method.")
    _require(
        cfg.policy.kind in ("classifier", "regressor"),
        "policy.kind",
        cfg.policy.kind,
        "'classifier' or 'regressor'",
    )
    uses_confidence = method.name == "confidence" or (
        cfg.experiment == "query_selection" and "confidence" in cfg.query_selection.methods
    )
    if uses_confidence:
        _require(
            cfg.policy.kind == "classifier",
            "method",
            "confidence",
            f"the confidence selector needs a classifier policy, but policy={cfg.policy.name} "
            f"is a regressor (choose {fitting_methods_text(cfg.policy.kind, METHOD_SCHEMAS)})",
        )
    for group in ("domain", "policy", "method", "scale"):
        OmegaConf.to_container(cfg[group], resolve=True, throw_on_missing=True)
    if cfg.experiment == "query_selection":
        check_method_overrides(cfg)
    _validate_fit_before_work(cfg)


def _validate_policy_fits_domain(cfg: DictConfig) -> None:
    """A classifier for a domain of discrete controls, a regressor for continuous ones."""
    target = cfg.domain.env.get("_target_")
    if not isinstance(target, str):
        return
    import importlib

    module, _, name = target.rpartition(".")
    try:
        env_class = getattr(importlib.import_module(module), name)
    except (ImportError, ValueError, AttributeError) as err:
        raise ConfigError(
            f"domain.env._target_={target!r} is not allowed: an importable environment class "
            f"({type(err).__name__}: {err})"
        ) from err
    control_type = getattr(env_class, "control_type", None)
    kind = cfg.policy.kind
    if control_type not in CONTROL_TYPE_OF_KIND.values() or kind not in CONTROL_TYPE_OF_KIND:
        return
    if CONTROL_TYPE_OF_KIND[kind] == control_type:
        return
    needed = next(k for k, t in CONTROL_TYPE_OF_KIND.items() if t == control_type)
    fits = [name for name, k in packaged_policies().items() if k == needed]
    raise ConfigError(
        f"policy={cfg.policy.name!r} is not allowed: domain={cfg.domain.name} has "
        f"{control_type} controls, which need a {needed} policy, and {cfg.policy.name} is a "
        f"{kind}; the policies that fit: {', '.join(fits) or 'none packaged'}"
    )


def _validate_random_sizes(cfg: DictConfig) -> None:
    """The random control's counts cover every online iteration, and the run it matches
    exists (found now rather than after Hydra has made the run's folder)."""
    method = cfg.method
    if method.get("name") != "random":
        return
    counts = method.get("counts")
    if counts is not None and len(counts) < cfg.iterations:
        raise ConfigError(
            f"method.counts={list(counts)!r} is not allowed: one count per online iteration, "
            f"{cfg.iterations} or more (iterations={cfg.iterations}), not {len(counts)}"
        )
    match_dir = method.get("match_dir")
    if match_dir:
        from pathlib import Path

        from shiv.app.results import RESULTS_FILE
        from shiv.app.run_identity import why_unfinished

        matched = Path(match_dir) / f"seed{int(cfg.seed)}"
        if (reason := why_unfinished(matched)) is not None:
            raise ConfigError(
                f"method.match_dir={match_dir!r} is not allowed: it must hold seed<seed>/"
                f"{RESULTS_FILE} of a finished run to match, and {matched} has {reason}"
            )


def _validate_fit_before_work(cfg: DictConfig) -> None:
    """What would otherwise fail only after work has started: a policy of the wrong kind
    for the domain's controls, and the random control's sizes."""
    _validate_policy_fits_domain(cfg)
    _validate_random_sizes(cfg)


def schema_method(cfg: DictConfig, name: str) -> DictConfig:
    """Selector ``name``'s schema defaults, bandwidths resolved from ``cfg.domain``."""
    context = OmegaConf.create({"domain": OmegaConf.to_container(cfg.domain, resolve=True)})
    context.method = OmegaConf.structured(METHOD_SCHEMAS[name])
    return context.method


def method_overrides(cfg: DictConfig) -> list[str]:
    """The ``method.*`` keys whose values differ from ``method=<name>``'s defaults."""
    given = OmegaConf.to_container(cfg.method, resolve=True)
    if given.get("name") not in METHOD_SCHEMAS:
        return []
    defaults = OmegaConf.to_container(schema_method(cfg, given["name"]), resolve=True)
    return sorted(k for k, v in given.items() if k not in defaults or defaults[k] != v)


def check_method_overrides(cfg: DictConfig) -> None:
    """Refuse ``method.*`` overrides the experiment would ignore: they reach only the
    selector ``method=`` names, so that one must be among ``query_selection.methods``."""
    methods = list(cfg.query_selection.methods)
    if cfg.method.name in methods or not (keys := method_overrides(cfg)):
        return
    key = keys[0]
    raise ConfigError(
        f"method.{key}={cfg.method.get(key)!r} is not allowed with experiment=query_selection "
        f"and method={cfg.method.name}: method.* overrides reach only the selector method= "
        f"names, which must be one of query_selection.methods {methods}"
    )


def _check_grid(key: str, grid: Any) -> None:
    if grid is None:
        return
    ok = len(grid) >= 1 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        for v in grid
    )
    _require(ok, key, list(grid), "null (the domain's grid) or a list of bandwidths > 0")


def check_auto(cfg: DictConfig, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Check ``auto`` and the ``tune`` keys; return ``kwargs`` with ``auto`` set aside.

    ``kwargs`` are the method's selector arguments; a bandwidth given as ``auto`` is
    replaced by the domain's value so that the selector's own checks still run on the
    rest. Any other string is refused, as is ``auto`` for a method other than SHIV.
    """
    kwargs = dict(kwargs)
    for key in AUTO_KEYS:
        value = kwargs.get(key)
        if not isinstance(value, str):
            continue
        _require(
            value == AUTO,
            f"method.{key}",
            value,
            "a bandwidth > 0 or 'auto' (the paper's grid search, shiv-tune)",
        )
        _require(
            cfg.method.name == "shiv",
            f"method.{key}",
            value,
            f"'auto' tunes SHIV's bandwidths only; method={cfg.method.name} needs a number",
        )
        kwargs[key] = float(cfg.domain[key])
    tune = cfg.tune
    _require(
        isinstance(tune.seed, int) and tune.seed >= 0,
        "tune.seed",
        tune.seed,
        "an integer >= 0 (a development seed, 5000-5999)",
    )
    _require(
        isinstance(tune.iterations, int) and tune.iterations >= 1,
        "tune.iterations",
        tune.iterations,
        "an integer >= 1 (the paper: 3)",
    )
    _require(
        isinstance(tune.tolerance, (int, float))
        and math.isfinite(tune.tolerance)
        and tune.tolerance >= 0,
        "tune.tolerance",
        tune.tolerance,
        "a relative loss tolerance >= 0",
    )
    _check_grid("tune.sigma_grid", tune.sigma_grid)
    _check_grid("tune.sigma_r_grid", tune.sigma_r_grid)
    return kwargs
