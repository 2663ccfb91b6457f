"""Whether every run of a reproduction's stage is already finished, so a resumed reproduction
need not launch it.

A launched stage finds its finished runs itself (each job composes its config, takes its
fingerprint and reuses the run with that fingerprint's manifest), but going through the
launcher costs about a second a job: resuming the paper-scale reproduction re-walked 1,889
finished runs in 20 minutes. Here the same check is made in the reproduction's own process,
with Hydra's compose API: each job's config is composed from the stage's overrides and the
job's sweeper parameters (:class:`JobConfigs`), its run directory resolved from
``hydra.sweep``, and its fingerprint compared with the run's manifest
(:func:`shiv.app.run_identity.finished_results`): all 2,513 jobs of the paper-scale
reproduction in 94 s.
Only a stage whose every job passes is skipped, and a run is taken as finished only when its
manifest names the very fingerprint the job would compute, so a changed config or code
launches the stage as before.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_module
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf, open_dict

from shiv.app.config import register_configs
from shiv.app.main import GROUP_DEFAULTS
from shiv.app.run import resolve_matched_counts
from shiv.app.run_identity import config_fingerprint, finished_results, mark_reused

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
    would only fail to match its run's manifest (the stage is then launched), never match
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


def job_run(sweep_dir: Path, cfg: DictConfig) -> tuple[Path, str]:
    """The run directory of a composed job (``hydra.sweep.subdir`` below ``sweep_dir``) and
    the fingerprint its run would compute (``shiv.app.run.run`` matches a random control's
    counts first)."""
    subdir = OmegaConf.select(cfg, "hydra.sweep.subdir")
    run_dir = Path(sweep_dir) / str(subdir) if subdir else Path(sweep_dir)
    with open_dict(cfg):
        del cfg["hydra"]
    if cfg.get("experiment") != "query_selection":
        cfg = resolve_matched_counts(cfg)
    return run_dir, config_fingerprint(cfg)


def finished_stage_runs(
    sweep_dir: Path, overrides: Sequence[str], jobs: Sequence[Mapping[str, str]]
) -> list[tuple[Path, str]] | None:
    """Every job's (run directory, fingerprint) when each holds its finished run, else None
    (at the first job that does not, or whose config cannot be composed here: the launched
    stage then reports what is wrong)."""
    if not jobs:
        return None
    register_configs()
    runs = []
    try:
        with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
            configs = JobConfigs(overrides)
            for job in jobs:
                run_dir, fingerprint = job_run(sweep_dir, configs(job))
                if finished_results(run_dir, fingerprint) is None:
                    return None
                runs.append((run_dir, fingerprint))
    except Exception as err:  # noqa: BLE001 - any failure means: launch the stage
        log.debug("finished-stage check of %s gave up: %s", sweep_dir, err)
        return None
    return runs


def skip_if_finished(
    sweep_dir: Path, overrides: Sequence[str], jobs: Sequence[Mapping[str, str]]
) -> bool:
    """True, and every run marked reused (as its job would mark it), when all of a stage's
    runs are finished."""
    runs = finished_stage_runs(sweep_dir, overrides, jobs)
    if runs is None:
        return False
    for run_dir, fingerprint in runs:
        mark_reused(run_dir, fingerprint)
    return True
