"""The paper's artifacts by name, each built by its kind's strategy object.

:data:`KINDS` maps a registry entry's ``kind`` (:mod:`shiv.experiments.registry`) to its
:class:`~shiv.experiments.artifacts.kind.ArtifactKind`; :func:`kind_of` is how the summary,
the report, the ablation table and the reproduction's plan ask an artifact what to do, and
:func:`aggregate` builds one artifact from its sweep's saved results.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from shiv.experiments.artifacts.equal_budget import EQUAL_BUDGET
from shiv.experiments.artifacts.kind import ArtifactKind
from shiv.experiments.artifacts.learning_curve import LEARNING_CURVE
from shiv.experiments.artifacts.query_selection import QUERY_SELECTION
from shiv.experiments.artifacts.sigma_procedure import SIGMA_PROCEDURE
from shiv.experiments.artifacts.sigma_table import SIGMA_TABLE
from shiv.experiments.registry import Artifact
from shiv.experiments.registry import artifact as registry_entry

#: Every kind of artifact, by the name a registry entry gives as its ``kind``.
KINDS: dict[str, ArtifactKind] = {
    "learning_curve": LEARNING_CURVE,
    "query_selection": QUERY_SELECTION,
    "sigma_table": SIGMA_TABLE,
    "sigma_procedure": SIGMA_PROCEDURE,
    "equal_budget": EQUAL_BUDGET,
}


def kind_of(entry: Artifact | str) -> ArtifactKind:
    """The strategy of ``entry`` (a registry entry or its name)."""
    if isinstance(entry, str):
        entry = registry_entry(entry)
    if entry.kind not in KINDS:
        raise KeyError(f"artifact {entry.name!r} has kind {entry.kind!r}; known: {sorted(KINDS)}")
    return KINDS[entry.kind]


def aggregate(
    artifact: str, results_dir: str | Path, out_dir: str | Path, skip_unfinished: bool = False
) -> pd.DataFrame:
    """Build ``artifact`` from the runs below ``results_dir`` into ``out_dir``.

    A results file that is not a finished run is an error naming it, unless
    ``skip_unfinished`` (then it is left out with a warning).
    """
    entry = registry_entry(artifact)
    return kind_of(entry).aggregate(entry, Path(results_dir), Path(out_dir), skip_unfinished)
