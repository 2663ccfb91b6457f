"""The paper's artifacts by name, each an aggregation of saved sweep results.

Which aggregation builds an artifact follows from its ``kind`` in the registry
(:mod:`shiv.experiments.registry`); the learning curves get their figure title from there.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from shiv.experiments.learning_curve import make_learning_curve
from shiv.experiments.query_selection_figure import make_query_selection
from shiv.experiments.registry import Artifact
from shiv.experiments.registry import artifact as registry_entry
from shiv.experiments.sigma_table import make_sigma_table


def _learning_curve(entry: Artifact, results: Path, out: Path, skip: bool) -> pd.DataFrame:
    # Every learning curve's headline is the reduction at the highest normalised performance
    # both mean curves reach, capped at 0.95 (measures.headline_level); the paper's thresholds
    # are extra rows.
    return make_learning_curve(
        results, out, artifact=entry.name, title=entry.figure_title, skip_unfinished=skip
    )


AGGREGATORS: dict[str, Callable[[Artifact, Path, Path, bool], pd.DataFrame]] = {
    "learning_curve": _learning_curve,
    "query_selection": lambda _, results, out, skip: make_query_selection(results, out, skip),
    "sigma_table": lambda _, results, out, skip: make_sigma_table(results, out, skip),
}


def aggregate(
    artifact: str, results_dir: str | Path, out_dir: str | Path, skip_unfinished: bool = False
) -> pd.DataFrame:
    """Build ``artifact`` from the runs below ``results_dir`` into ``out_dir``.

    A results file that is not a finished run is an error naming it, unless
    ``skip_unfinished`` (then it is left out with a warning).
    """
    entry = registry_entry(artifact)
    return AGGREGATORS[entry.kind](entry, Path(results_dir), Path(out_dir), skip_unfinished)
