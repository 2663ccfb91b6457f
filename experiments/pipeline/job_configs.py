"""A job's config, composed in-process as its ``shiv-run -m`` job composes it, and what it
gives: the job's run directory and the fingerprint its run would compute.

The reproduction composes every job here, with Hydra's compose API (:class:`JobConfigs`:
the stage's overrides, then the job's sweeper parameters, as the basic sweeper appends
them), both in its own process (to find a finished run without launching anything: a run
is finished only when its manifest names the very fingerprint the job would compute,
:func:`shiv.app.run_identity.finished_results`) and in the worker that runs the job
(:mod:`shiv.experiments.pipeline.worker`).
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydra import compose
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf, open_dict

from shiv.app.main import GROUP_DEFAULTS
from shiv.app.run import resolve_matched_counts
from shiv.app.run_identity import config_fingerprint, finished_results

log = logging.getLogger(__name__)


#: The config groups a sweeper parameter may choose (``method=shiv``): a job's config is
#: composed once per choice of them; its other parameters (``seed``, ``method.budget``) are
#: set on a copy, as a command-line override sets a value.
GROUPS = tuple(GROUP_DEFAULTS)


def job_overrides(overrides: Sequence[str], job: Mapping[str, str]) -> list[str]:
    """The overrides a job of the sweep composes with: the stage's (its launcher's too, which
    its ``hydra.launcher.*`` settings need), then its sweeper parameters, as the basic
    sweeper appends them."""
    return [*overrides, *(f"{key}={value}" for key, value in job.items())]


def override_value(key: str, value: str) -> Any:
    """``value`` typed as Hydra's override parser types it (``3`` an int, ``0.05`` a float)."""
    (override,) = OverridesParser.create().parse_overrides([f"{key}={value}"])
    return override.value()


class JobConfigs:
    """Each job's config, composed as its ``shiv-run -m`` job composes it.

    Composing takes about half a second, most of it the defaults list; the jobs of a stage
    differ in a few values, so each choice of config groups is composed once and a job's
    other parameters are set on a copy. A config that came out otherwise than the job's own
    would only fail to match its run's manifest (the run is then computed), never match
    another run's.
    """

    def __init__(self, overrides: Sequence[str]) -> None:
        self.overrides = list(overrides)
        self.composed: dict[tuple[tuple[str, str], ...], DictConfig] = {}

    def __call__(self, job: Mapping[str, str]) -> DictConfig:
        groups = tuple((k, v) for k, v in job.items() if k in GROUPS)
        if groups not in self.composed:
            chosen = job_overrides(self.overrides, dict(groups))
            self.composed[groups] = compose("config", overrides=chosen, return_hydra_config=True)
        cfg = copy.deepcopy(self.composed[groups])
        for key, value in job.items():
            if key not in GROUPS:
                OmegaConf.update(cfg, key, override_value(key, value), merge=False)
        return cfg


def run_dir_of(sweep_dir: Path, cfg: DictConfig) -> Path:
    """The run directory of a composed job (``hydra.sweep.subdir`` below ``sweep_dir``)."""
    subdir = OmegaConf.select(cfg, "hydra.sweep.subdir")
    return Path(sweep_dir) / str(subdir) if subdir else Path(sweep_dir)


def fingerprint_of(cfg: DictConfig) -> str:
    """The fingerprint the run of a composed job would compute (``shiv.app.run.run``
    matches a random control's counts first, so that job's SHIV run must be finished)."""
    cfg = cfg.copy()
    with open_dict(cfg):
        del cfg["hydra"]
    if cfg.get("experiment") != "query_selection":
        cfg = resolve_matched_counts(cfg)
    return config_fingerprint(cfg)


def finished_run(sweep_dir: Path, cfg: DictConfig) -> tuple[Path, str, bool]:
    """(run directory, fingerprint, whether it holds that fingerprint's finished run)."""
    run_dir = run_dir_of(sweep_dir, cfg)
    fingerprint = fingerprint_of(cfg)
    return run_dir, fingerprint, finished_results(run_dir, fingerprint) is not None
