"""The pieces of one run, built from its config: the environment, the policy, the kernel
engine, the query selector and the oracles (supervisor and demonstrator).

Each builder takes the run's config (and what it depends on) and returns an unfitted object;
every stochastic piece gets a seed derived from the run's ``seed``, so the same config and
seed build the same run.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from shiv.app.config import METHOD_ONLY_KEYS, ConfigError, constructor_keys
from shiv.seeding import derive_seed

if TYPE_CHECKING:  # the domains and the supervisor load Gymnasium and scikit-learn, which
    # checking a config (shiv.app.validation uses the keyword helpers below) does not need
    from shiv.domains.base import ShivEnv

log = logging.getLogger(__name__)


def takes_trial_seed(target: Any) -> bool:
    """Whether the environment class ``target`` names takes ``trial_seed`` (True when it
    cannot be told: a ``**kwargs`` constructor, a target that is no class)."""
    keys = constructor_keys(target) if isinstance(target, str) else None
    return keys is None or "trial_seed" in keys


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


def kernel_settings(cfg: DictConfig) -> dict[str, Any]:
    """``cfg.domain.kernel`` as :class:`shiv.kernels.KernelEngine` keywords, with a null
    ``approx_seed`` derived from the run's seed."""
    settings = dict(OmegaConf.to_container(cfg.domain.kernel, resolve=True))
    if settings.get("approx_seed") is None:
        settings["approx_seed"] = derive_seed(int(cfg.seed), "nystroem")
    return settings


def build_env(cfg: DictConfig) -> ShivEnv:
    """The domain's environment for trial ``cfg.seed``.

    ``trial_seed`` (the track, the start pose, the clutter: what a seed of a sweep varies) is
    passed to an environment whose constructor takes it; one that does not (your own, say)
    is built without it, and one log line says that every seed then runs the same trial,
    its episodes still starting from the seeds ``reset(seed=...)`` derives from the run's.
    An environment without the :class:`ShivEnv` methods the learner calls is one line naming
    its class and what it lacks.
    """
    target = cfg.domain.env.get("_target_")
    if takes_trial_seed(target):
        env = instantiate(cfg.domain.env, trial_seed=int(cfg.seed), _convert_="all")
    else:
        log.info(
            "%s takes no trial_seed: every seed runs the same trial (its episodes still start "
            "from reset(seed=...) seeds derived from seed=%d); add a trial_seed parameter to "
            "vary the trial with the seed",
            target,
            int(cfg.seed),
        )
        env = instantiate(cfg.domain.env, _convert_="all")
    from shiv.learner import check_env

    try:
        check_env(env)
    except TypeError as err:
        raise ConfigError(f"domain.env._target_={target!r} is not allowed: {err}") from err
    return env


def build_policy(cfg: DictConfig) -> Any:
    """The unfitted policy of ``cfg.policy``; a Gram-matrix SVM gets one cache for the run.

    An estimator with an unset ``random_state`` (e.g. ``LinearSVC``, whose liblinear solver
    visits the samples in random order) gets one derived from the run's seed, so that the
    same config and seed give the same policy.
    """
    estimator = instantiate(cfg.policy.estimator, _convert_="all")
    params = estimator.get_params()
    if "random_state" in params and params["random_state"] is None:
        estimator.set_params(random_state=derive_seed(int(cfg.seed), "policy"))
    if "gram_cache" in estimator.get_params():
        from shiv.policies.gram_svm import GramCache

        estimator.set_params(gram_cache=GramCache())
    return estimator


def make_selector(method: DictConfig, engine: Any, seed: int) -> Any:
    """Instantiate a method config, giving it the run's kernel engine and seed if it takes them."""
    params = {"_target_": method._target_, **selector_kwargs(method)}
    selector = instantiate(params)
    if "engine" in selector.get_params():
        selector.set_params(engine=engine)
    if "random_state" in selector.get_params():
        selector.set_params(random_state=derive_seed(seed, "selector"))
    return selector


def build_engine(cfg: DictConfig, env: ShivEnv) -> Any:
    """The run's kernel engine: ``cfg.domain.kernel`` plus the env's feature weights."""
    from shiv.kernels import KernelEngine

    return KernelEngine(**kernel_settings(cfg), feature_weights=env.feature_weights)


def build_selector(cfg: DictConfig, env: ShivEnv) -> Any:
    """The query selector of ``cfg.method``; kernel selectors get one engine for the run."""
    return make_selector(cfg.method, build_engine(cfg, env), int(cfg.seed))


def build_oracles(
    cfg: Any, env: ShivEnv, run_dir: str | Path, config_hash: str = "", person: Any = None
) -> tuple[Any, Any]:
    """The run's supervisor and its human demonstrator (None: the env's ``demo_action``).

    ``person`` stands in for the person at the keys (tests: a
    :class:`shiv.human.person.ScriptedPerson`); without it ``supervisor.person=scripted``
    makes one.
    """
    settings = cfg.get("supervisor") or {"name": "scripted"}
    human_supervisor = settings.get("name", "scripted") == "human"
    human_demonstrator = cfg.get("demonstrator", "scripted") == "human"
    if not (human_supervisor or human_demonstrator):
        from shiv.supervisor import Supervisor

        return Supervisor(env), None
    from shiv.human import availability_problem

    if (problem := availability_problem()) is not None:
        raise ConfigError(problem)
    from shiv.human.supervisor import human_oracles

    supervisor, demonstrator = human_oracles(
        env,
        run_dir,
        settings,
        supervisor=human_supervisor,
        demonstrator=human_demonstrator,
        config_hash=config_hash,
        person=person,
    )
    if supervisor is None:
        from shiv.supervisor import Supervisor

        supervisor = Supervisor(env)
    return supervisor, demonstrator
