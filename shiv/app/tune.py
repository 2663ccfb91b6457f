"""``method.sigma=auto`` and ``shiv-tune``: the paper's grid search for SHIV's bandwidths.

The paper (Sec. VI) tuned sigma and sigma_r "by performing a grid search over different
values on the surrogate loss for a single trial of SHIV for 3 iterations";
:func:`shiv.tuning.tune_bandwidths` is that search (its docstring states how we read it:
the loss of the final policy on a held-out roll-out of its own, and the fewest labels
within 10 % of the best loss). Here it runs on a domain of the config:

* the trial is the domain's trial ``tune.seed`` (default 5000, a development seed, never
  the run's own seed), with its scripted demonstrator and supervisor whoever labels the
  run, the run's policy, scale sizes (horizon, D0) and SHIV's other parameters, for
  ``tune.iterations`` (3) iterations;
* the grid of a key set to ``auto`` is ``tune.sigma_grid`` / ``tune.sigma_r_grid``, or the
  domain's (:func:`default_grid`); a key not set to ``auto`` keeps its value; both ``auto``
  search the product of the two grids;
* a finished search is kept in ``tune.cache_dir`` under a hash of everything it depends on
  (the domain, policy and method configs, the sizes, the grids, the tuning seed and the
  ``shiv`` source), behind a file lock, so the 40 runs of a sweep search once, even when
  they start together.

:func:`resolve_auto_bandwidths` (called by :func:`shiv.app.run.run` before the selector is
built) replaces ``auto`` by the chosen values, logs the table and writes it beside the run
(:data:`GRID_FILE`); results.csv records ``sigma_chosen`` / ``sigma_r_chosen``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sys
import warnings
from pathlib import Path
from typing import Any

import hydra
import pandas as pd
from filelock import FileLock
from omegaconf import DictConfig, OmegaConf, open_dict

from shiv.app.config import AUTO, AUTO_KEYS, ConfigError, register_configs
from shiv.app.validation import validate
from shiv.atomic import write_csv_atomic, write_text_atomic
from shiv.tuning import FLAT_LOSS, flat_loss_note, log_grid, tune_bandwidths

log = logging.getLogger(__name__)

#: The method keys ``auto`` may stand for, and their results.csv columns.
TUNED_KEYS = AUTO_KEYS
CHOSEN_COLUMNS = {"sigma": "sigma_chosen", "sigma_r": "sigma_r_chosen"}
#: The grid table written beside a run that tuned.
GRID_FILE = "sigma_grid.csv"

#: Driving's grid: Table I's values from 50 to 350 and three below, where the flag share of
#: a roll-out still changes with sigma on our standardised HOG distances (Table I's sigma =
#: 1 asks about every state and is left out). scale=quick tries four of them.
DRIVING_GRID = (5.0, 10.0, 25.0, 50.0, 100.0, 150.0, 200.0, 250.0, 350.0)
DRIVING_QUICK_GRID = (10.0, 50.0, 200.0, 350.0)


def default_grid(domain: str, value: float, quick: bool = False) -> list[float]:
    """The bandwidths tried around the domain's paper value ``value``.

    Driving: :data:`DRIVING_GRID` (:data:`DRIVING_QUICK_GRID` at scale=quick); any other
    domain: ``value * 2**j``, j in -2..2, a log-scale grid of two octaves each side (needle
    sigma = 2: 0.5 to 8; grasping sigma = 6: 1.5 to 24), and one octave each side at
    scale=quick (j in -1..1), so that a quick search of both keys tries 9 pairs, not 25.
    """
    if domain == "driving":
        return list(DRIVING_QUICK_GRID if quick else DRIVING_GRID)
    return log_grid(value, octaves=1 if quick else 2)


def auto_keys(method: Any) -> list[str]:
    """The keys of ``method`` set to ``auto``."""
    return [key for key in TUNED_KEYS if method.get(key) == AUTO]


def grids(cfg: DictConfig, keys: list[str]) -> dict[str, list[float]]:
    """The bandwidths tried per key: the grid of an ``auto`` key, else its one value."""
    quick = cfg.scale.name == "quick"
    out = {}
    for key in TUNED_KEYS:
        if key not in keys:
            out[key] = [float(cfg.method[key])]
            continue
        given = cfg.tune.get(f"{key}_grid")
        out[key] = (
            [float(v) for v in given]
            if given is not None
            else default_grid(cfg.domain.name, float(cfg.domain[key]), quick)
        )
    return out


def tuning_key(cfg: DictConfig, keys: list[str]) -> str:
    """A hash of everything the search's result depends on (its cache address)."""
    from shiv.app.run_identity import code_fingerprint

    method = OmegaConf.to_container(cfg.method, resolve=True)
    content = {
        "domain": OmegaConf.to_container(cfg.domain, resolve=True),
        "policy": OmegaConf.to_container(cfg.policy, resolve=True),
        "method": method,
        "sizes": {k: cfg[k] for k in ("horizon", "demo_episodes", "demo_horizon")},
        "d_dtype": cfg.scale.d_dtype,
        "tune": {
            "seed": cfg.tune.seed,
            "iterations": cfg.tune.iterations,
            "tolerance": cfg.tune.tolerance,
        },
        "grids": grids(cfg, keys),
        "code": code_fingerprint(),
    }
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _trial(cfg: DictConfig) -> tuple[DictConfig, Any, int]:
    """The tuning trial's config (the run's with ``seed = tune.seed``), its domain and seed."""
    from shiv.app.builders import build_env

    seed = int(cfg.tune.seed)
    trial = cfg.copy()
    with open_dict(trial):
        trial.seed = seed
    return trial, build_env(trial), seed


def _selector_factory(trial: DictConfig, env: Any, seed: int) -> Any:
    """``(sigma, sigma_r) -> SHIV`` with the trial's other method parameters and engine."""
    from shiv.app.builders import build_engine, make_selector

    def selector(sigma: float, sigma_r: float) -> Any:
        method = trial.method.copy()
        with open_dict(method):
            method.sigma, method.sigma_r = sigma, sigma_r
        return make_selector(method, build_engine(trial, env), seed)

    return selector


def _demonstrations(cfg: DictConfig, env: Any) -> Any:
    from shiv.supervisor import collect_demonstrations

    return lambda s: collect_demonstrations(env, int(cfg.demo_episodes), int(cfg.demo_horizon), s)


def _report(row: dict[str, float]) -> None:
    log.info(
        "  sigma %g, sigma_r %g: loss %.4g +- %.2g, %d labels",
        row["sigma"],
        row["sigma_r"],
        row["loss"],
        row["loss_se"],
        row["labels"],
    )


def search(
    cfg: DictConfig, keys: list[str], done: dict[tuple[float, float], dict] | None = None
) -> pd.DataFrame:
    """Run the grid search for ``keys`` on the domain's trial ``tune.seed``; the table.
    ``done``: grid points already measured (:func:`grid_point_rows`), taken as they are."""
    from shiv.app.builders import build_policy

    trial, env, seed = _trial(cfg)
    grid = grids(cfg, keys)
    log.info(
        "tuning %s of %s on trial %d: sigma in %s, sigma_r in %s, %d iterations each",
        " and ".join(keys),
        cfg.domain.name,
        seed,
        grid["sigma"],
        grid["sigma_r"],
        cfg.tune.iterations,
    )
    try:
        with warnings.catch_warnings():  # the flat-loss note is reported with the table
            warnings.filterwarnings("ignore", message=FLAT_LOSS)
            result = tune_bandwidths(
                env,
                build_policy(trial),
                _demonstrations(cfg, env),
                grid["sigma"],
                grid["sigma_r"],
                horizon=int(cfg.horizon),
                iterations=int(cfg.tune.iterations),
                seed=seed,
                tolerance=float(cfg.tune.tolerance),
                make_selector=_selector_factory(trial, env, seed),
                on_trial=_report,
                done=done,
            )
    finally:
        env.close()
    return result.table


def grid_points(cfg: DictConfig) -> list[tuple[float, float]]:
    """The (sigma, sigma_r) pairs the search of ``cfg`` measures (none if nothing is
    ``auto``)."""
    keys = auto_keys(cfg.method)
    if not keys:
        return []
    grid = grids(cfg, keys)
    return [(float(s), float(r)) for s in grid["sigma"] for r in grid["sigma_r"]]


def _points_dir(cfg: DictConfig, keys: list[str]) -> Path:
    return Path(cfg.tune.cache_dir) / f"{cfg.domain.name}-{tuning_key(cfg, keys)}-points"


def _point_path(cfg: DictConfig, keys: list[str], sigma: float, sigma_r: float) -> Path:
    return _points_dir(cfg, keys) / f"sigma={float(sigma)!r},sigma_r={float(sigma_r)!r}.json"


def grid_point_rows(cfg: DictConfig, keys: list[str]) -> dict[tuple[float, float], dict]:
    """The grid points of ``cfg``'s search already measured on their own
    (:func:`measure_grid_point`), by (sigma, sigma_r); none without a cache."""
    if cfg.tune.cache_dir is None:
        return {}
    rows = {}
    for sigma, sigma_r in grid_points(cfg):
        path = _point_path(cfg, keys, sigma, sigma_r)
        try:
            rows[(sigma, sigma_r)] = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
    return rows


def grid_point_done(cfg: DictConfig, sigma: float, sigma_r: float) -> bool:
    """Whether the grid point (``sigma``, ``sigma_r``) of ``cfg``'s search is measured."""
    keys = auto_keys(cfg.method)
    return cfg.tune.cache_dir is not None and _point_path(cfg, keys, sigma, sigma_r).is_file()


def measure_grid_point(cfg: DictConfig, sigma: float, sigma_r: float) -> dict[str, float]:
    """One grid point of ``cfg``'s search, measured alone and kept in ``tune.cache_dir``
    (JSON, so its floats come back bit for bit), so that a reproduction runs the points of a
    search side by side and the run that tunes reads them (:func:`tuned_table`). Its row is
    the one the whole search in one process would measure (:func:`shiv.tuning.grid_point`)."""
    from shiv.app.builders import build_policy
    from shiv.tuning import grid_point

    keys = auto_keys(cfg.method)
    if cfg.tune.cache_dir is None or not keys:
        raise ValueError("a grid point is measured for a search with a tuning cache only")
    path = _point_path(cfg, keys, sigma, sigma_r)
    path.parent.mkdir(parents=True, exist_ok=True)
    with FileLock(str(path) + ".lock"):
        if path.is_file():
            return json.loads(path.read_text())
        trial, env, seed = _trial(cfg)
        try:
            X0, U0 = _demonstrations(cfg, env)(seed)
            row = grid_point(
                env,
                build_policy(trial),
                X0,
                U0,
                sigma,
                sigma_r,
                horizon=int(cfg.horizon),
                iterations=int(cfg.tune.iterations),
                seed=seed,
                make_selector=_selector_factory(trial, env, seed),
            )
        finally:
            env.close()
        _report(row)
        write_text_atomic(json.dumps(row), path)
    return row


def tuned_table(cfg: DictConfig, keys: list[str]) -> tuple[pd.DataFrame, bool]:
    """The grid table for ``keys``: from the cache if this search was done, else computed
    (and cached). Returns (table, whether it came from the cache)."""
    if cfg.tune.cache_dir is None:
        return search(cfg, keys), False
    directory = Path(cfg.tune.cache_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{cfg.domain.name}-{tuning_key(cfg, keys)}.csv"
    with FileLock(str(path) + ".lock"):
        if path.is_file():
            log.info("tuning: reusing the grid search in %s", path)
            return pd.read_csv(path), True
        table = search(cfg, keys, grid_point_rows(cfg, keys))
        write_csv_atomic(table, path)
    return table, False


def chosen_values(table: pd.DataFrame, keys: list[str]) -> dict[str, float]:
    """``{key: value}`` of the table's chosen row for the tuned keys."""
    row = table[table["chosen"].astype(bool)].iloc[0]
    return {key: float(row[key]) for key in keys}


def at_grid_edge(table: pd.DataFrame, keys: list[str]) -> list[str]:
    """One note per tuned key whose chosen value is its grid's smallest or largest (the
    best bandwidth may lie outside the grid: widen it with ``tune.<key>_grid``)."""
    row = table[table["chosen"].astype(bool)].iloc[0]
    notes = []
    for key in keys:
        values = table[key].unique()
        if len(values) > 1 and row[key] in (values.min(), values.max()):
            edge = "largest" if row[key] == values.max() else "smallest"
            notes.append(
                f"the chosen {key} = {row[key]:g} is the grid's {edge}: the best may lie "
                f"beyond it (widen tune.{key}_grid)"
            )
    return notes


def tuning_notes(table: pd.DataFrame, keys: list[str]) -> list[str]:
    """What a grid table warrants saying: a chosen value at the grid's edge
    (:func:`at_grid_edge`), a loss flat across the grid (:func:`shiv.tuning.flat_loss_note`)."""
    flat = flat_loss_note(table)
    return [*at_grid_edge(table, keys), *([flat] if flat is not None else [])]


def format_table(table: pd.DataFrame) -> str:
    """The grid table as text: sigma, sigma_r, surrogate loss, labels, and the choice."""
    shown = table.copy()
    shown["chosen"] = ["<- chosen" if c else "" for c in shown["chosen"].astype(bool)]
    shown["within_tolerance"] = ["yes" if w else "" for w in shown["within_tolerance"]]
    return shown.to_string(index=False, float_format=lambda v: f"{v:.4g}")


def resolve_auto_bandwidths(
    cfg: DictConfig, *, run_dir: str | Path | None = None
) -> tuple[DictConfig, dict[str, float]]:
    """``method.sigma=auto`` / ``method.sigma_r=auto`` replaced by the grid search's choice.

    Returns the config with numbers in their place and ``chosen``, e.g.
    ``{"sigma_chosen": 2.0}`` (empty when nothing is ``auto``: the config is returned as
    it is). With ``run_dir`` the grid table is written there as :data:`GRID_FILE`.
    """
    keys = auto_keys(cfg.method)
    if not keys:
        return cfg, {}
    table, cached = tuned_table(cfg, keys)
    values = chosen_values(table, keys)
    log.info(
        "tuning (%s): %s\n%s",
        "cached" if cached else "computed",
        ", ".join(f"{k} = {v:g}" for k, v in values.items()),
        format_table(table),
    )
    for note in tuning_notes(table, keys):
        log.warning("tuning: %s", note)
    if run_dir is not None:
        write_csv_atomic(table, Path(run_dir) / GRID_FILE)
    cfg = cfg.copy()
    with open_dict(cfg):
        for key, value in values.items():
            cfg.method[key] = value
    return cfg, {CHOSEN_COLUMNS[key]: value for key, value in values.items()}


@hydra.main(config_path="pkg://shiv.conf", config_name="config", version_base="1.3")
def _hydra_main(cfg: DictConfig) -> None:
    if cfg.method.name != "shiv":
        print(
            f"shiv-tune: method={cfg.method.name} is not allowed: shiv-tune tunes SHIV's "
            "bandwidths (method=shiv)",
            file=sys.stderr,
        )
        sys.exit(2)
    if not auto_keys(cfg.method):
        with open_dict(cfg):
            cfg.method.sigma = AUTO
    try:
        validate(cfg)
    except ConfigError as err:
        print(f"shiv-tune: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    keys = auto_keys(cfg.method)
    table, cached = tuned_table(cfg, keys)
    values = chosen_values(table, keys)
    print(
        f"Grid search for {' and '.join(keys)} of {cfg.domain.name} (paper Sec. VI): one SHIV "
        f"trial of {cfg.tune.iterations} iterations per value on development trial "
        f"{cfg.tune.seed}; loss = mean surrogate loss of the final policy on a held-out "
        f"roll-out; chosen = fewest labels within {cfg.tune.tolerance:.0%} of the best loss"
        + (" (cached)" if cached else "")
    )
    print(format_table(table))
    paper = {key: float(cfg.domain[key]) for key in keys}
    print("chosen: " + ", ".join(f"{k} = {v:g} (paper: {paper[k]:g})" for k, v in values.items()))
    for note in tuning_notes(table, keys):
        print(f"note: {note}")


#: Where shiv-tune's own Hydra files go (its log), unless the command line says otherwise.
TUNE_RUN_DIR = "hydra.run.dir=outputs/tuning/runs/${now:%Y-%m-%d_%H-%M-%S}"


def main() -> None:
    """Console-script entry point: ``shiv-tune domain=<d> [key=value ...]``."""
    from shiv.app.memory import prefer_small_pages

    prefer_small_pages()
    register_configs()
    given = {arg.partition("=")[0] for arg in sys.argv[1:]}
    if "hydra.run.dir" not in given:
        sys.argv.append(TUNE_RUN_DIR)
    if "hydra.job.name" not in given:
        sys.argv.append("hydra.job.name=shiv-tune")
    _hydra_main()


if __name__ == "__main__":
    main()
