"""Structured-config schemas behind the YAML in ``conf/``.

Every config group has a dataclass schema registered in Hydra's ConfigStore under
``schema/<group>/<option>``; each YAML option pulls its schema in through its defaults list,
so a mistyped key or a wrong type fails when the config is composed. Value ranges are
checked by :func:`validate`, which the CLI calls before any work is done, so a bad value
never leaves a half-written run behind.

Each parameter of a library class has its default and its range in one place, the class:
a schema field that is a constructor parameter takes its default from the constructor's
signature (:func:`default_of`); a method's schema is derived whole from its selector's
constructor (:func:`method_schema`), found through the ``_target_`` of its YAML; and
:func:`validate` builds the selector of ``method`` and the kernel engine of
``domain.kernel`` and lets their own ``check_params()`` speak (a bandwidth > 0, nu in
(0, 1], ...), reporting the value under its config key. What only the application knows
(sizes, seeds, oracles, which keys a group has, a classifier policy for the confidence
selector) is checked here.
"""

from __future__ import annotations

import collections.abc
import copy
import dataclasses
import inspect
import math
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import yaml
from hydra.core.config_store import ConfigStore
from hydra.utils import get_class
from omegaconf import MISSING, SI, DictConfig, OmegaConf

from shiv.app.bookkeeping import BOOKKEEPING
from shiv.app.methods import fitting_methods_text
from shiv.app.signatures import SHIV, KernelEngine, OnlineLearner, class_stub
from shiv.params import InvalidParameterError, is_finite_number
from shiv.rounds import STORAGE_DTYPES
from shiv.seeding import derive_seed

#: Keys of every method config that only the application reads, never passed to the
#: selector's constructor: ``name`` (the option), ``match_dir`` (a sweep directory whose runs'
#: query counts a selector with a ``counts`` parameter matches, seed by seed) and ``budget``
#: (null: the selector's own rule; else the share b in (0, 1] of each roll-out asked about).
METHOD_ONLY_KEYS = ("name", "match_dir", "budget")


def default_of(cls: type, parameter: str) -> Any:
    """The default of ``cls``'s constructor parameter ``parameter``.

    The schemas take their defaults from here, so a default lives in the library class
    alone and the config cannot drift from what the class does when built without it.
    """
    return inspect.signature(cls).parameters[parameter].default


class ConfigError(ValueError):
    """A config value outside what is allowed; the message names key, value and range."""


def _require(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")


@dataclass
class ScaleSizes:
    """The sizes a scale sets: iterations, roll-out horizon, the demonstrations of D0 and the
    evaluation episodes each policy is scored on (one unless a domain says otherwise: quick
    runs are smoke tests)."""

    iterations: int = MISSING
    horizon: int = MISSING
    demo_episodes: int = MISSING
    demo_horizon: int = MISSING
    eval_episodes: int = 1


@dataclass
class KernelConfig:
    """The run's kernel engine: storage precision, when to standardise, and its floor.

    ``standardise``: ``refit`` re-estimates the per-feature scale on the current D at every
    fit (the authors' code refits ``StandardScaler`` each time it trains); ``frozen`` keeps
    the scale of D0 (this project's earlier behaviour, kept as an ablation).

    ``approx``: ``none`` holds the n x n squared distances of D (exact); ``nystroem`` holds
    n x ``n_components`` distances to landmark rows drawn with ``approx_seed`` and fits the
    large one-class SVMs on Nystroem features; ``auto`` (default) is exact up to
    ``approx_threshold`` rows of D and Nystroem above (logged once when it switches). The
    paper's data sets (<= 5,500 rows) stay exact. See ``shiv.kernels.approx``.
    ``exact_max_rows``: on the Nystroem path, level sets of at most this many rows are still
    solved exactly (0: none is, every one-class SVM uses the Nystroem features; null: the
    library's ``shiv.kernels.approx.EXACT_MAX_ROWS``, 5,000).
    ``approx_seed``: null (default) derives the landmarks' seed from the run's ``seed``
    (:func:`kernel_settings`), so every stochastic piece follows the run seed; an integer
    fixes it.
    """

    dtype: str = default_of(KernelEngine, "dtype")
    min_scale: float = default_of(KernelEngine, "min_scale")
    standardise: str = default_of(KernelEngine, "standardise")
    approx: str = default_of(KernelEngine, "approx")
    n_components: int = default_of(KernelEngine, "n_components")
    approx_seed: int | None = None
    approx_threshold: int = default_of(KernelEngine, "approx_threshold")
    exact_max_rows: int | None = default_of(KernelEngine, "exact_max_rows")


@dataclass
class DomainConfig(ScaleSizes):
    """A task: its environment and its paper parameters (paper Sec. VI-A).

    The top-level fields are the paper scale; ``quick`` shrinks them so a run takes seconds.
    ``sigma``, ``sigma_r`` and ``eps`` are the domain's SHIV defaults, read by the method
    configs through interpolation so ``method=shiv`` picks up each domain's bandwidths.
    ``eval_episodes`` (a size, so ``quick`` has its own) and ``eval_horizon``: the run-level
    defaults of the evaluation episodes each iteration's policy is scored on (null horizon:
    the run's).
    """

    name: str = MISSING
    env: Any = MISSING
    sigma: float = MISSING
    sigma_r: float = MISSING
    eps: Any = default_of(SHIV, "eps")
    stop_cost: float | None = None
    supervisor_episodes: int = 1
    eval_horizon: int | None = None
    kernel: KernelConfig = field(default_factory=KernelConfig)
    quick: ScaleSizes = field(default_factory=ScaleSizes)


def _mapping(path: Any) -> dict | None:
    """The YAML mapping in ``path``; None for an empty or unreadable file, which the CLI
    names in one line if it is chosen (``shiv.app.main.broken_group_file``)."""
    try:
        content = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        return None
    return content if isinstance(content, dict) else None


#: Constructor parameters of a domain's environment that a run supplies itself: the trial.
ENV_RUN_SUPPLIED = ("trial_seed",)


def env_schema(target: str) -> type:
    """The schema of ``domain.env`` for the environment class ``target`` names: its
    ``_target_`` and every constructor parameter but :data:`ENV_RUN_SUPPLIED`, with the
    constructor's defaults, so a domain's YAML holds only the values that differ from them
    and a mistyped key fails when the config is composed."""
    cls = class_stub(target)
    try:
        hints = typing.get_type_hints(cls.__init__)
    except (NameError, TypeError):
        hints = {}
    fields: list[tuple[str, Any, Any]] = [("_target_", str, field(default=target))]
    for key, parameter in inspect.signature(cls.__init__).parameters.items():
        if key == "self" or key in ENV_RUN_SUPPLIED or parameter.kind in _VARIADIC:
            continue
        default = MISSING if parameter.default is inspect.Parameter.empty else parameter.default
        fields.append((key, _schema_type(hints.get(key, Any)), _default_field(default)))
    return dataclasses.make_dataclass(f"{cls.__name__}Config", fields)


def domain_targets(directory: Any) -> dict[str, str]:
    """Each ``<name>.yaml`` of a domain config directory and the environment class its
    ``domain.env._target_`` names: a domain is its package plus that YAML."""
    targets = {}
    for path in sorted(directory.iterdir(), key=lambda p: p.name):
        if path.name.endswith(".yaml") and (content := _mapping(path)) is not None:
            target = OmegaConf.select(OmegaConf.create(content), "domain.env._target_")
            if not isinstance(target, str):
                raise ConfigError(
                    f"conf/domain/{path.name} has no domain.env._target_: name the "
                    "environment class, e.g. shiv.domains.needle.NeedleEnv"
                )
            targets[path.name.removesuffix(".yaml")] = target
    return targets


#: The environment class of every ``domain`` option (``conf/domain/*.yaml``).
DOMAIN_TARGETS: dict[str, str] = domain_targets(resources.files("shiv.conf") / "domain")


@dataclass
class PolicyConfig:
    """A scikit-learn estimator built with ``hydra.utils.instantiate(estimator)``."""

    name: str = MISSING
    kind: str = MISSING
    estimator: dict[str, Any] = MISSING


#: Constructor parameters a run supplies itself: its one kernel engine, a seed derived from
#: its ``seed``. They are not config keys.
RUN_SUPPLIED = ("engine", "random_state")

#: Selector parameters that default to the domain's value of the same name (its SHIV
#: bandwidths and eps), so ``method=shiv`` picks up each domain's paper values.
DOMAIN_DEFAULTS = ("sigma", "sigma_r", "eps")

#: Selector parameters that also take ``auto`` when the config is composed: the bandwidth
#: is then chosen on development data before the selector is built (``shiv.app.tune``).
AUTO_KEYS = ("sigma", "sigma_r")
#: What an automatically chosen bandwidth is written as.
AUTO = "auto"


def _schema_type(hint: Any) -> Any:
    """A constructor annotation as a type OmegaConf can enforce (``Any`` where it has none):
    a number, string or bool; ``X | None``; a list of one of those (from any sequence)."""
    if hint in (int, float, str, bool):
        return hint
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        inner = _schema_type(rest[0]) if len(rest) == 1 else Any
        return Any if inner is Any else (inner | None if len(rest) < len(args) else inner)
    if origin in (list, tuple, collections.abc.Sequence) and args:
        item = _schema_type(args[0])
        if item is not Any and (len(args) == 1 or args[1:] == (Ellipsis,)):
            return list[item]
    return Any


def _method_field(name: str, parameter: inspect.Parameter, hint: Any) -> tuple[str, Any, Any]:
    """One schema field of a selector parameter: its type and its default (the
    constructor's, the domain's for :data:`DOMAIN_DEFAULTS`, MISSING if required)."""
    kind = Any if name in AUTO_KEYS else _schema_type(hint)
    if name in DOMAIN_DEFAULTS:
        default = SI(f"${{domain.{name}}}")
    elif parameter.default is inspect.Parameter.empty:
        default = MISSING
    else:
        default = parameter.default
    return name, kind, _default_field(default)


def _default_field(default: Any) -> Any:
    """A dataclass field with ``default``; a list, tuple or dict default is copied per
    instance (a dataclass refuses a shared mutable default)."""
    if isinstance(default, (list, tuple, dict)):
        value = list(default) if isinstance(default, tuple) else default
        return field(default_factory=lambda: copy.deepcopy(value))
    return field(default=default)


def method_schema(name: str, target: str) -> type:
    """The config schema of option ``method=<name>``, derived from the constructor of the
    selector class ``target`` names.

    Fields, in order: ``_target_`` and ``name``; every keyword parameter of the constructor
    but :data:`RUN_SUPPLIED`, typed from its annotation and defaulting to the constructor's
    default (or to the domain's value, :data:`DOMAIN_DEFAULTS`); then the keys only the
    application reads, :data:`METHOD_ONLY_KEYS`. A mistyped key or a value of the wrong type
    fails when the config is composed; ranges are the class's ``check_params()``.
    """
    cls = class_stub(target)
    try:
        hints = typing.get_type_hints(cls.__init__)
    except (NameError, TypeError):
        hints = {}
    fields: list[tuple[str, Any, Any]] = [
        ("_target_", str, field(default=target)),
        ("name", str, field(default=name)),
    ]
    for key, parameter in inspect.signature(cls.__init__).parameters.items():
        if key in ("self", *RUN_SUPPLIED, *METHOD_ONLY_KEYS) or parameter.kind in _VARIADIC:
            continue
        fields.append(_method_field(key, parameter, hints.get(key, Any)))
    fields += [
        ("match_dir", str | None, field(default=None)),
        ("budget", float | None, field(default=None)),
    ]
    schema_name = f"{cls.__name__}Config"
    return dataclasses.make_dataclass(schema_name, fields, namespace={"__doc__": cls.__doc__})


_VARIADIC = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def method_schemas(directory: Any) -> dict[str, type]:
    """A schema per ``<name>.yaml`` of a method config directory, from the class its
    ``_target_`` names: a selector is its class plus that YAML, listed nowhere else."""
    schemas = {}
    for path in sorted(directory.iterdir(), key=lambda p: p.name):
        if not path.name.endswith(".yaml") or (content := _mapping(path)) is None:
            continue
        name = path.name.removesuffix(".yaml")
        target = content.get("_target_")
        if not isinstance(target, str):
            raise ConfigError(
                f"conf/method/{path.name} has no _target_: name the selector class, e.g. "
                "_target_: shiv.selectors.SHIV"
            )
        schemas[name] = method_schema(name, target)
    return schemas


#: The schema of every ``method`` option (``conf/method/*.yaml``).
METHOD_SCHEMAS: dict[str, type] = method_schemas(resources.files("shiv.conf") / "method")

#: The selectors the query-selection experiment (paper Fig. 6) compares: the paper's five in
#: its order of bars, then the peers' gates (ensemble variance, SafeDAgger's safety classifier,
#: nearest-neighbour distance); the one list (the reproduction's registry reads it).
FIG6_SELECTORS: tuple[str, ...] = (
    "confidence",
    "mmd",
    "qbc",
    "novelty",
    "shiv",
    "ensemble",
    "safedagger",
    "knn",
)


@dataclass
class ScaleConfig(ScaleSizes):
    """``paper``, ``quick`` or ``long``: where the top-level sizes come from.

    ``d_dtype``: storage precision of the learner's D (``shiv.rounds.LearningRounds``);
    ``keep_trajectories``: whether every iteration's roll-out is kept until the run ends
    (False: only the latest). The defaults keep the paper pipeline's values; ``scale=long``
    sets float32 and False so that D and the roll-outs stay bounded past 10^5 states.
    """

    name: str = MISSING
    d_dtype: str = default_of(OnlineLearner, "d_dtype")
    keep_trajectories: bool = default_of(OnlineLearner, "keep_trajectories")


@dataclass
class QuerySelectionConfig:
    """The selectors the query-selection experiment (paper Fig. 6) compares."""

    methods: list[str] = field(default_factory=lambda: list(FIG6_SELECTORS))


EXPERIMENTS = ("learn", "query_selection")

#: Who labels and who demonstrates: a program, or a person at the window (shiv.human).
ORACLES = ("scripted", "human")


def human_domains() -> tuple[str, ...]:
    """The ``domain`` options whose package declares a human UI (``HUMAN_UI``)."""
    from shiv.human import human_ui_name

    return tuple(n for n, t in DOMAIN_TARGETS.items() if human_ui_name(get_class(t)) is not None)


@dataclass
class SupervisorConfig:
    """Who labels the flagged states (``supervisor=scripted`` or ``human``) and the window.

    ``human``: a person in a pygame window (driving and grasping; the needle task keeps its
    scripted supervisor). ``replay_frames`` roll-out frames before each state are replayed at
    ``replay_fps``; a human demonstration (``demonstrator=human``) runs at ``demo_fps``
    controls a second. ``person: scripted`` lets a program press the keys (tests, headless
    runs), with ``person_input`` keys or gamepad and ``person_delay_s`` its mean delay;
    ``screenshot``: a PNG path to save the window at the 20th state shown.
    """

    name: str = "scripted"
    replay_frames: int = 10
    replay_fps: float = 10.0
    demo_fps: float = 10.0
    person: str | None = None
    person_input: str = "keys"
    person_delay_s: float = 0.3
    screenshot: str | None = None


@dataclass
class TuneConfig:
    """``method.sigma=auto`` / ``method.sigma_r=auto``: the grid search of :mod:`shiv.tuning`.

    ``seed``: the tuning trial's seed, a development seed (5000-5999; an evaluation seed is
    not refused, but choosing a bandwidth on the seeds you report biases them).
    ``iterations``: SHIV iterations per grid point (the paper: 3). ``tolerance``: the
    relative loss tolerance of :func:`shiv.tuning.choose`. ``sigma_grid``, ``sigma_r_grid``:
    the bandwidths tried (null: the domain's grid, :func:`shiv.app.tune.default_grid`).
    ``cache_dir``: where finished grid searches are kept, keyed by their content (null: no
    cache).
    """

    seed: int = 5000
    iterations: int = 3
    tolerance: float = 0.1
    sigma_grid: list[float] | None = None
    sigma_r_grid: list[float] | None = None
    cache_dir: str | None = "outputs/tuning"


@dataclass
class RunConfig:
    """The top-level config of ``shiv-run``.

    ``eval_episodes`` (>= 1) evaluation episodes of ``eval_horizon`` steps score each
    iteration's policy; ``audit`` labels every roll-out state for the record (never with a
    human supervisor). ``cache_dir``: where the work every method of a seed shares (D0,
    C_sup, iteration 0's roll-out, evaluation and audit labels) is kept and reused, keyed
    by everything it depends on (:mod:`shiv.app.cache`; results are the same either way,
    so it is not part of a run's identity); null (default): no cache.
    """

    domain: DomainConfig = MISSING
    policy: PolicyConfig = MISSING
    method: Any = MISSING
    scale: ScaleConfig = MISSING
    sweep: Any = None
    experiment: str = "learn"
    query_selection: QuerySelectionConfig = field(default_factory=QuerySelectionConfig)
    supervisor: SupervisorConfig = field(default_factory=SupervisorConfig)
    tune: TuneConfig = field(default_factory=TuneConfig)
    demonstrator: str = "scripted"
    seed: int = 0
    iterations: int = SI("${scale.iterations}")
    horizon: int = SI("${scale.horizon}")
    demo_episodes: int = SI("${scale.demo_episodes}")
    demo_horizon: int = SI("${scale.demo_horizon}")
    eval_episodes: int = SI("${scale.eval_episodes}")
    eval_horizon: int | None = SI("${domain.eval_horizon}")
    audit: bool = True
    progress: bool = True
    pictures: bool = True
    resume: bool = True
    # Seconds of learning between the learner's checkpoints (0: after every iteration, each
    # iteration's results.csv flushed to the disk, as with a person labelling); bookkeeping:
    # results are the same either way.
    checkpoint_every_s: float = 30.0
    output_dir: str = SI("${hydra:runtime.output_dir}")
    # The shared-work cache's directory (null: off); bookkeeping, like output_dir.
    cache_dir: str | None = None


def register_configs(method_dirs: typing.Iterable[Any] = ()) -> None:
    """Store every schema in Hydra's ConfigStore (called before ``hydra.main`` composes).

    ``method_dirs``: further directories of method YAMLs (a config directory added to
    Hydra's search path) whose selectors get a schema too.
    """
    for directory in method_dirs:
        METHOD_SCHEMAS.update(method_schemas(directory))
    OmegaConf.register_new_resolver("shiv_options", config_options, replace=True)
    OmegaConf.register_new_resolver("shiv_bookkeeping", lambda: list(BOOKKEEPING), replace=True)
    cs = ConfigStore.instance()
    from shiv.app.run_identity import register_run_id_resolver

    register_run_id_resolver()
    cs.store(name="run_schema", node=RunConfig)
    cs.store(group="schema/domain", name="domain", node=DomainConfig)
    cs.store(group="schema/policy", name="policy", node=PolicyConfig)
    cs.store(group="schema/scale", name="scale", node=ScaleConfig)
    cs.store(group="schema/supervisor", name="supervisor", node=SupervisorConfig)
    for name, schema in METHOD_SCHEMAS.items():
        cs.store(group="schema/method", name=name, node=schema)
    for name, target in DOMAIN_TARGETS.items():
        cs.store(group="schema/env", name=name, node=env_schema(target))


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


def _constructor_keys(target: str) -> set[str] | None:
    """The keyword parameters of the class ``target`` names (None: unknown or **kwargs)."""
    try:
        signature = inspect.signature(get_class(target).__init__)
    except (ImportError, ValueError, TypeError, AttributeError):
        return None
    params = signature.parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.name != "self"}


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


def config_options(group: str) -> str:
    """The options of config group ``group`` as ``a | b | c`` (the help text's lists, so
    they cannot drift from ``conf/<group>/``)."""
    folder = resources.files("shiv.conf") / group
    names = sorted(
        p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml")
    )
    return " | ".join(names)


def selector_kwargs(method: DictConfig) -> dict[str, Any]:
    """The constructor arguments of the selector a method config names (its resolved keys
    but ``_target_`` and :data:`METHOD_ONLY_KEYS`). For the random control a budget is its
    rate: ``method=random method.budget=b`` asks a random share b of each roll-out, the
    reference every selector's budget is compared with."""
    params = OmegaConf.to_container(method, resolve=True)
    budget = params.get("budget")
    for key in ("_target_", *METHOD_ONLY_KEYS):
        params.pop(key, None)
    unsized = params.get("counts") is None and method.get("match_dir") is None
    if budget is not None and "rate" in params and params.get("rate") is None and unsized:
        params["rate"] = budget
    return params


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


def kernel_settings(cfg: DictConfig) -> dict[str, Any]:
    """``cfg.domain.kernel`` as :class:`shiv.kernels.KernelEngine` keywords, with a null
    ``approx_seed`` derived from the run's seed."""
    settings = dict(OmegaConf.to_container(cfg.domain.kernel, resolve=True))
    if settings.get("approx_seed") is None:
        settings["approx_seed"] = derive_seed(int(cfg.seed), "nystroem")
    return settings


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
        env_keys = _constructor_keys(cfg.domain.env._target_)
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


#: What a policy of each kind learns: a classifier discrete controls, a regressor
#: continuous ones (paper Sec. VI-A: a linear SVM for driving, kernel ridge otherwise).
CONTROL_TYPE_OF_KIND = {"classifier": "discrete", "regressor": "continuous"}


def packaged_policies() -> dict[str, str]:
    """Each packaged ``policy=`` option and its ``kind``, from ``conf/policy/*.yaml``."""
    from importlib import resources

    import yaml

    kinds = {}
    for path in resources.files("shiv.conf").joinpath("policy").iterdir():
        if path.name.endswith(".yaml"):
            try:
                content = yaml.safe_load(path.read_text())
            except yaml.YAMLError:
                continue
            if isinstance(content, dict) and content.get("kind") in CONTROL_TYPE_OF_KIND:
                kinds[path.name.removesuffix(".yaml")] = content["kind"]
    return dict(sorted(kinds.items()))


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
