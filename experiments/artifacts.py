"""The paper's artifacts by name, each an aggregation of saved sweep results."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

import pandas as pd

from shiv.experiments.learning_curve import make_learning_curve
from shiv.experiments.query_selection_figure import make_query_selection
from shiv.experiments.sigma_table import make_sigma_table

Aggregator = Callable[[Path, Path], pd.DataFrame]

ARTIFACTS: dict[str, Aggregator] = {
    "fig3_driving": partial(
        make_learning_curve, artifact="fig3_driving", title="Fig. 3: driving (HOG features)"
    ),
    "fig4_grasping": partial(
        make_learning_curve, artifact="fig4_grasping", title="Fig. 4: grasping in clutter"
    ),
    # Every learning curve's headline is the reduction at the highest normalised performance
    # both mean curves reach, capped at 0.95 (issue 9); the paper's thresholds are extra rows.
    "fig5_needle": partial(
        make_learning_curve, artifact="fig5_needle", title="Fig. 5: needle insertion"
    ),
    "fig6_query_selection": make_query_selection,
    "table1_sigma_sensitivity": make_sigma_table,
}


def aggregate(
    artifact: str, results_dir: str | Path, out_dir: str | Path, skip_unfinished: bool = False
) -> pd.DataFrame:
    """Build ``artifact`` from the runs below ``results_dir`` into ``out_dir``.

    A results file that is not a finished run is an error naming it, unless
    ``skip_unfinished`` (then it is left out with a warning).
    """
    if artifact not in ARTIFACTS:
        raise KeyError(f"unknown artifact {artifact!r}; choose one of {sorted(ARTIFACTS)}")
    return ARTIFACTS[artifact](Path(results_dir), Path(out_dir), skip_unfinished=skip_unfinished)
