"""The end of ``shiv-run -m sweep=budget domain=<any>``: each selector against random at equal
budgets, in one table.

The reproduction's equal-budget artifacts (``budget_driving`` ...) are aggregated by
:mod:`shiv.experiments.artifacts.equal_budget`; this callback runs the same aggregation on
the sweep of any domain, yours included (``conf/sweep/budget.yaml``), writes its files into
the sweep directory and prints per selector and budget: the labels, the normalised performance minus
random's at the same budget (paired by seed, averaged over the online iterations) with its
95 % seed-bootstrap interval, and the verdict.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from shiv.experiments.artifacts.equal_budget import make_equal_budget, with_budget_performance
from shiv.experiments.io import load_results
from shiv.experiments.measures import N_BOOT, can_normalise

log = logging.getLogger(__name__)


def _verdict(low: float, high: float) -> str:
    """Which side of zero the interval of (selector - random) lies on, in a few words."""

    if not (math.isfinite(low) and math.isfinite(high)):
        return "no interval"
    if low > 0:
        return "beats random"
    if high < 0:
        return "random beats it"
    return "no difference shown"


def budget_table(sweep_dir: str | Path, domain: str, n_boot: int | None = None) -> str:
    """Aggregate the equal-budget sweep in ``sweep_dir`` (its files written there) and
    return the table the console shows."""

    sweep_dir = Path(sweep_dir)
    artifact = f"budget_{domain}"
    versus = make_equal_budget(
        sweep_dir,
        sweep_dir,
        artifact,
        domain,
        f"Equal budgets: {domain}",
        n_boot=N_BOOT if n_boot is None else n_boot,
        skip_unfinished=True,
    )
    data = with_budget_performance(load_results(sweep_dir, skip_unfinished=True))
    seeds = int(data["seed"].nunique())
    base = float(data[data["iteration"] == 0].groupby("seed")["cost"].mean().mean())
    sup = float(data.groupby("seed")["supervisor_cost"].first().mean())
    head = (
        f"equal budgets on {domain} ({seeds} seeds; files in {sweep_dir}): normalised "
        "performance minus random's at the same budget, paired by seed, mean over the online "
        "iterations, 95 % bootstrap interval"
    )
    if not can_normalise(base, sup):
        return (
            f"{head}\nnothing to compare: the D0 policy already matches the supervisor "
            f"(C_base {base:.4g}, C_sup {sup:.4g}); normalised performance is undefined "
            "(a longer horizon, more iterations or scale=paper give the learner room)"
        )
    rows = [("selector", "budget", "labels", "random's", "minus random", "verdict")]
    for r in versus.itertuples():
        interval = (
            f"{r.difference:+.3f} [{r.ci_low:+.3f}, {r.ci_high:+.3f}]"
            if np.isfinite(r.difference)
            else "n/a"
        )
        rows.append(
            (
                r.selector,
                f"{100 * r.budget:g} %",
                f"{r.labels_selector:.0f}" if np.isfinite(r.labels_selector) else "n/a",
                f"{r.labels_random:.0f}" if np.isfinite(r.labels_random) else "n/a",
                interval,
                _verdict(r.ci_low, r.ci_high),
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join([head, *(line.rstrip() for line in lines)])


class EqualBudgetTable(Callback):
    """On ``on_multirun_end`` of ``sweep=budget``: :func:`budget_table`, printed. Runs in
    the launching process whatever the launcher and reads only the saved results."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        try:
            table = budget_table(sweep_dir, str(config.domain.name))
        except (FileNotFoundError, KeyError, ValueError) as err:
            log.warning("no equal-budget table for %s: %s", sweep_dir, err)
            return
        print(table, flush=True)
