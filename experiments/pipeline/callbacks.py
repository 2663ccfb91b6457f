"""Hydra callbacks that aggregate a sweep when it ends: a paper sweep into its artifact, an
ad-hoc sweep into a table of its swept values."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)


class AggregateArtifact(Callback):
    """On ``on_multirun_end``, turn the sweep directory's results into ``artifact``.

    Runs in the launching process whatever the launcher (joblib, Ray, submitit), after every
    job has finished, and reads only the saved ``results.csv`` files.
    """

    def __init__(self, artifact: str, out_dir: str | None = None) -> None:
        self.artifact = artifact
        self.out_dir = out_dir

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from shiv.experiments.artifacts import aggregate

        sweep_dir = Path(config.hydra.sweep.dir)
        out = Path(self.out_dir) if self.out_dir else sweep_dir
        summary = aggregate(self.artifact, sweep_dir, out)
        log.info("%s written to %s\n%s", self.artifact, out, summary.to_string(index=False))


#: The table an ad-hoc sweep writes into its sweep directory.
SWEEP_SUMMARY = "sweep_summary.csv"


def swept_keys(config: DictConfig) -> list[str]:
    """The keys a sweep varies (its command line's sweeps and ``hydra.sweeper.params``),
    the seed excepted, in the order given."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    arguments = list(OmegaConf.to_container(config.hydra.overrides.task, resolve=False))
    params = config.hydra.sweeper.get("params") or {}
    arguments += [f"{key}={value}" for key, value in params.items()]
    keys: list[str] = []
    for override in OverridesParser.create().parse_overrides(arguments):
        key = override.key_or_group
        if override.is_sweep_override() and key != "seed" and key not in keys:
            keys.append(key)
    return keys


def _column(key: str, frame: pd.DataFrame) -> str | None:
    """The results.csv column holding a swept key's value (a group's option: its name)."""
    for column in (key, f"{key}.name"):
        if column in frame:
            return column
    return None


def summarise_sweep(sweep_dir: str | Path, keys: list[str]) -> pd.DataFrame:
    """Per value of the swept ``keys``: the seeds, the final cost and the states labelled,
    mean and standard error over the seeds' finished runs below ``sweep_dir``.

    The final cost is the last iteration's ``eval_cost`` where the runs measured it, else
    its ``cost`` (the column is named in the table).
    """
    from shiv.experiments.io import load_results
    from shiv.experiments.measures import standard_error

    frame = load_results(sweep_dir, skip_unfinished=True)
    final = frame.sort_values("iteration").groupby("run_dir", sort=False).tail(1)
    cost = "eval_cost" if "eval_cost" in final and final["eval_cost"].notna().any() else "cost"
    columns = [c for c in dict.fromkeys(_column(k, final) for k in keys) if c is not None]
    columns = columns or ["method"]
    rows = []
    for values, runs in final.groupby(columns, sort=True, dropna=False):
        values = values if isinstance(values, tuple) else (values,)
        rows.append(
            {
                **dict(zip(columns, values, strict=True)),
                "seeds": int(runs["seed"].nunique()),
                f"final_{cost}_mean": float(runs[cost].mean()),
                f"final_{cost}_se": standard_error(runs[cost]),
                "states_labeled_mean": float(runs["states_labeled"].mean()),
                "states_labeled_se": standard_error(runs["states_labeled"]),
            }
        )
    return pd.DataFrame(rows)


def format_summary(table: pd.DataFrame) -> str:
    """The table as the console shows it: each measure as ``mean ± se``."""
    shown = table.copy()
    for mean in [c for c in table if c.endswith("_mean")]:
        stem = mean.removesuffix("_mean")
        shown[stem] = [
            f"{m:.4g} ± {s:.2g}" for m, s in zip(table[mean], table[f"{stem}_se"], strict=True)
        ]
        shown = shown.drop(columns=[mean, f"{stem}_se"])
    return shown.to_string(index=False)


class SweepSummary(Callback):
    """On ``on_multirun_end`` of an ad-hoc sweep (no ``sweep=<artifact>``, whose own callback
    aggregates it): print the table of :func:`summarise_sweep` and write it to
    ``<sweep dir>/sweep_summary.csv``.

    Runs in the launching process whatever the launcher, after every job has finished, and
    reads only the saved ``results.csv`` files (so it also summarises reused runs).
    """

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from shiv.atomic import write_csv_atomic

        if config.hydra.runtime.choices.get("sweep") not in (None, "none"):
            return
        sweep_dir = Path(config.hydra.sweep.dir)
        try:
            table = summarise_sweep(sweep_dir, swept_keys(config))
        except (FileNotFoundError, KeyError) as err:
            log.warning("no sweep summary for %s: %s", sweep_dir, err)
            return
        path = write_csv_atomic(table, sweep_dir / SWEEP_SUMMARY)
        print(f"sweep summary ({path}):\n{format_summary(table)}", flush=True)
