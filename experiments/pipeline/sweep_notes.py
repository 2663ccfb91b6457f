"""What a sweep's end says besides its table: that there was nothing to compare.

At quick scale (a smoke test) the policy trained on D0 often already does as well as the
supervisor (quick needle: 1.37 cm against 1.36), so normalised performance,
(C_base - C) / (C_base - C_sup), is undefined and no method can be told from another; the
sweep's table of final costs would not say so. :class:`NothingToCompare` does, per domain of
the sweep, with the reproduction's own rule (:func:`shiv.experiments.measures.can_normalise`).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from shiv.experiments.io import load_results
from shiv.experiments.measures import can_normalise, measured_costs, normalisation_constants

log = logging.getLogger(__name__)


def nothing_to_compare(sweep_dir: str | Path) -> list[str]:
    """One line per domain of the sweep in ``sweep_dir`` whose D0 policy already matches the
    supervisor (none: every domain can be compared, or no run finished)."""
    try:
        frame = load_results(sweep_dir, skip_unfinished=True)
    except (FileNotFoundError, ValueError, KeyError):
        return []
    lines = []
    for domain, runs in frame.groupby("domain", sort=True):
        c_base, c_sup = normalisation_constants(runs)
        if can_normalise(c_base, c_sup):
            continue
        measure = measured_costs(runs).attrs.get("cost_measure", "cost")
        seeds = int(runs["seed"].nunique())
        quick = set(runs["scale"].astype(str)) == {"quick"} if "scale" in runs else False
        advice = (
            "scale=quick is a smoke test: scale=paper (or a longer horizon, more iterations) "
            "gives the learner room"
            if quick
            else "a longer horizon, more iterations or a harder task give the learner room"
        )
        lines.append(
            f"nothing to compare on {domain}: the D0 policy already matches the supervisor "
            f"(C_base {c_base:.4g}, C_sup {c_sup:.4g}: {measure}, mean over {seeds} "
            f"seed{'s' if seeds != 1 else ''}), so normalised performance is undefined and no "
            f"method can be told from another; {advice}"
        )
    return lines


class NothingToCompare(Callback):
    """On ``on_multirun_end``: :func:`nothing_to_compare`, printed (the equal-budget sweep's
    own table says it already)."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        if config.hydra.runtime.choices.get("sweep") == "budget":
            return
        for line in nothing_to_compare(Path(config.hydra.sweep.dir)):
            print(line, flush=True)
