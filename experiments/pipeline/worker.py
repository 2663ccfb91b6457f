"""One job, run where a worker runs it: a pool's process or a Ray task, many jobs a process.

A worker composes a job's config with Hydra's compose API exactly as the job's ``shiv-run
-m`` call would (:class:`~shiv.experiments.pipeline.job_configs.JobConfigs`: the stage's
overrides, then the job's sweeper parameters), checks it (:func:`shiv.app.validation.validate`)
and calls the run (:func:`shiv.app.main.task`) with its run directory as output, its log
in ``shiv-run.log`` there as Hydra's job logging would write it. A grid job measures its
point of a bandwidth search (:func:`shiv.app.tune.measure_grid_point`). Nothing of a job
stays in the process but the imports, composed configs and caches keyed by content, so a
run's results do not depend on which worker ran it or what it ran before; a worker pays
Python's and Hydra's start-up once, not once a run.
"""

from __future__ import annotations

import logging
import os
import time
import traceback
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

#: Hydra's default job-logging format: each run's ``shiv-run.log`` reads as a launched job's.
LOG_FORMAT = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s"
#: BLAS threads per worker: one, as joblib's workers had (two workers on two cores), so the
#: linear algebra rounds as it did; a variable the user set wins.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

_state: dict[str, Any] = {}


def worker_environment() -> dict[str, str]:
    """The environment a worker process starts with: one BLAS thread unless set."""
    env = dict(os.environ)
    for variable in THREAD_VARIABLES:
        env.setdefault(variable, "1")
    return env


def _initialise() -> None:
    """Once per process: the configs' schemas, Hydra's config module, small pages."""
    if _state:
        return
    from hydra import initialize_config_module

    from shiv.app.config import register_configs
    from shiv.app.main import log_shiv_warnings
    from shiv.app.memory import prefer_small_pages

    prefer_small_pages()
    register_configs()
    logging.captureWarnings(True)  # a run's warnings into its own log, not the console
    log_shiv_warnings()
    context = initialize_config_module(config_module="shiv.conf", version_base="1.3")
    context.__enter__()
    _state["hydra"] = context
    _state["configs"] = {}
    logging.getLogger().setLevel(logging.INFO)


def compose_job(overrides: tuple[str, ...], params: dict[str, str]) -> Any:
    """The config of a job (``hydra`` node included), composed in this process."""
    from shiv.experiments.pipeline.job_configs import JobConfigs

    _initialise()
    configs = _state["configs"]
    if overrides not in configs:
        configs[overrides] = JobConfigs(list(overrides))
    return configs[overrides](params)


def run_payload(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one job (:func:`payload_of`'s dict); its outcome as a dict: ``status`` (``done``
    or ``failed``), ``error`` (a line, then the traceback), ``worker``, ``start``/``end``
    (``time.time()``)."""
    start = time.time()
    worker = f"{os.uname().nodename}:{os.getpid()}"
    outcome: dict[str, Any] = {"job": payload["job"], "worker": worker}
    try:
        cfg = compose_job(tuple(payload["overrides"]), dict(payload["params"]))
        from omegaconf import open_dict

        from shiv.experiments.pipeline.job_configs import run_dir_of

        run_dir = run_dir_of(Path(payload["sweep_dir"]), cfg)
        with open_dict(cfg):
            del cfg["hydra"]
            cfg.output_dir = str(run_dir)
        if payload.get("point"):
            from shiv.app.tune import measure_grid_point

            measure_grid_point(cfg, *payload["point"])
        else:
            _run(cfg, run_dir, payload)
        outcome["status"] = "done"
    except Exception as err:  # noqa: BLE001 - a job's failure is its outcome
        outcome["status"] = "failed"
        outcome["error"] = f"{type(err).__name__}: {err}\n{traceback.format_exc()}"
    outcome["start"], outcome["end"] = start, time.time()
    return outcome


def _run(cfg: Any, run_dir: Path, payload: dict[str, Any]) -> None:
    """Validate and run ``cfg`` into ``run_dir``, logging to its ``shiv-run.log``; the Hydra
    records a launched job leaves (``.hydra/config.yaml``, ``overrides.yaml``) too."""
    from shiv.app.main import task
    from shiv.app.validation import validate

    validate(cfg)
    run_dir.mkdir(parents=True, exist_ok=True)
    records = run_dir / ".hydra"
    records.mkdir(exist_ok=True)
    OmegaConf.save(cfg, records / "config.yaml")
    overrides = [*payload["overrides"], *(f"{k}={v}" for k, v in payload["params"].items())]
    OmegaConf.save(OmegaConf.create(overrides), records / "overrides.yaml")
    handler = logging.FileHandler(run_dir / "shiv-run.log")
    handler.setFormatter(logging.Formatter(LOG_FORMAT))
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        task(cfg)
    finally:
        root.removeHandler(handler)
        handler.close()
