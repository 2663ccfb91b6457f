"""Structured-config schemas behind the YAML in ``conf/``, and their registration.

Every config group has a dataclass schema registered in Hydra's ConfigStore under
``schema/<group>/<option>``; each YAML option pulls its schema in through its defaults list,
so a mistyped key or a wrong type fails when the config is composed. Value ranges are
checked by :func:`shiv.app.validation.validate`, which the CLI calls before any work is done,
so a bad value never leaves a half-written run behind.

Each parameter of a library class has its default and its range in one place, the class:
a schema field that is a constructor parameter takes its default from the constructor's
signature (:func:`default_of`); a method's schema is derived whole from its selector's
constructor (:func:`method_schema`), found through the ``_target_`` of its YAML, and a
domain's ``env`` schema from its environment's constructor (:func:`env_schema`).
"""

from __future__ import annotations

import collections.abc
import copy
import dataclasses
import inspect
import types
import typing
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import yaml
from hydra.core.config_store import ConfigStore
from hydra.utils import get_class
from omegaconf import MISSING, SI, OmegaConf

from shiv.app.bookkeeping import BOOKKEEPING
from shiv.app.query_selection import QuerySelectionConfig
from shiv.app.signatures import SHIV, KernelEngine, OnlineLearner, class_stub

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


def read_yaml_mapping(path: Any) -> dict | None:
    """The YAML mapping in ``path`` (a file of ``conf/`` or of a user's config directory); None
    for an empty or unreadable file, which the CLI names in one line if it is chosen
    (``shiv.app.main.broken_group_file``). Every reader of a group's YAML goes through it."""
    try:
        content = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        return None
    return content if isinstance(content, dict) else None


#: Constructor parameters of a domain's environment that a run supplies itself: the trial.
ENV_RUN_SUPPLIED = ("trial_seed",)


def constructor_keys(target: str) -> set[str] | None:
    """The keyword parameters of the class ``target`` names (None: unknown or **kwargs)."""
    try:
        signature = inspect.signature(get_class(target).__init__)
    except (ImportError, ValueError, TypeError, AttributeError):
        return None
    params = signature.parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.name != "self"}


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
        if path.name.endswith(".yaml") and (content := read_yaml_mapping(path)) is not None:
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
        if not path.name.endswith(".yaml") or (content := read_yaml_mapping(path)) is None:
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


EXPERIMENTS = ("learn", "query_selection")

#: Which iterations the evaluation episodes score (``eval_iterations``): every one, or
#: iteration 0 and the last; the learner's ``shiv.learner.EVAL_ITERATIONS`` (not imported:
#: reading a config loads no science library).
EVAL_ITERATIONS = ("all", "ends")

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
    iteration's policy (``eval_iterations: all``) or only iteration 0's and the last one's
    (``ends``: all that Table I reads); ``audit`` labels every roll-out state for the record
    (never with a human supervisor). A paper sweep sets both to what its artifact reads
    (docs/reproduction.md, "What each sweep computes"): e.g. Fig. 3-5 audit SHIV's runs only,
    ``audit: ${shiv_method_in:shiv}`` (true when ``method.name`` is one of those named).
    ``cache_dir``: where the work every method of a seed shares (D0,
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
    eval_iterations: str = "all"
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


def config_options(group: str) -> str:
    """The options of config group ``group`` as ``a | b | c`` (the help text's lists, so
    they cannot drift from ``conf/<group>/``)."""
    folder = resources.files("shiv.conf") / group
    names = sorted(
        p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml")
    )
    return " | ".join(names)


#: What a policy of each kind learns: a classifier discrete controls, a regressor
#: continuous ones (paper Sec. VI-A: a linear SVM for driving, kernel ridge otherwise).
CONTROL_TYPE_OF_KIND = {"classifier": "discrete", "regressor": "continuous"}


def packaged_policies() -> dict[str, str]:
    """Each packaged ``policy=`` option and its ``kind``, from ``conf/policy/*.yaml``."""
    kinds = {}
    for path in resources.files("shiv.conf").joinpath("policy").iterdir():
        if not path.name.endswith(".yaml") or (content := read_yaml_mapping(path)) is None:
            continue
        if content.get("kind") in CONTROL_TYPE_OF_KIND:
            kinds[path.name.removesuffix(".yaml")] = content["kind"]
    return dict(sorted(kinds.items()))


def method_in(*names: str, _root_: Any) -> bool:
    """``${shiv_method_in:a,b}``: whether the run's method (``method.name``) is one of those
    named, so that a sweep computes something for some of its methods only (Fig. 3-5 audit
    SHIV's runs, the only ones whose audit an artifact reads)."""
    return str(OmegaConf.select(_root_, "method.name")) in {str(n) for n in names}


def register_configs(method_dirs: typing.Iterable[Any] = ()) -> None:
    """Store every schema in Hydra's ConfigStore (called before ``hydra.main`` composes).

    ``method_dirs``: further directories of method YAMLs (a config directory added to
    Hydra's search path) whose selectors get a schema too.
    """
    for directory in method_dirs:
        METHOD_SCHEMAS.update(method_schemas(directory))
    OmegaConf.register_new_resolver("shiv_options", config_options, replace=True)
    OmegaConf.register_new_resolver("shiv_bookkeeping", lambda: list(BOOKKEEPING), replace=True)
    OmegaConf.register_new_resolver("shiv_method_in", method_in, replace=True)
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
