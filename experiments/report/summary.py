"""``summary.csv``: one row per headline quantity of the paper, ours beside the paper's.

Columns ``artifact, quantity, unit, paper, ours, ci_low, ci_high, scale``. The quantities, their
units and the paper's values come from each artifact's kind
(:meth:`shiv.experiments.artifacts.kind.ArtifactKind.quantities`):

- ``{driving,grasping,needle}_query_reduction``: the headline, 1 - L_SHIV / L_DAgger at the
  highest normalised performance both mean curves reach, capped at 0.95 (a fraction), with
  its bootstrap interval, from the learning-curve artifact's ``<artifact>_reduction.csv``;
  ``<domain>_headline_level`` is that level; ``<domain>_at_<t>_query_reduction`` the
  reduction at the paper's thresholds t = 0.95, 0.9, 0.8;
- ``<domain>_shiv_minus_random``: SHIV's normalised performance minus that of the random
  control matched to its queries per iteration, paired by seed and averaged over the online
  iterations (``<artifact>_random.csv``); positive: SHIV beats random;
- ``fig6_miss_rate_<selector>`` and ``fig6_query_rate_<selector>`` (percent): the mean over
  tracks of the per-track rates; ``fig6_random_miss_rate_<selector>``: a random selector's
  expected miss rate at that selector's query rate, 100 - query rate;
  ``fig6_beats_random_<selector>``: the mean over tracks of (random's expected miss - the
  selector's miss), in percentage points;
- ``table1_performance_sigma_<s>`` and ``table1_labels_sigma_<s>``: final normalised
  performance and states labelled for SHIV with bandwidth s, for each s the sweep runs.
- ``<domain>_budget_<b>_<selector>_minus_random``: at budget b (percent of each roll-out),
  the selector's normalised performance minus random's asking as many, paired by seed and
  averaged over the online iterations (``budget_<domain>_vs_random.csv``); no paper value.

Every interval (``ci_low``, ``ci_high``) is a 95 % percentile interval of
``scipy.stats.bootstrap`` over seeds, each from its own generator derived from the
reproduction's seed and the quantity's name
(:func:`shiv.experiments.measures.bootstrap_rng`), so the file is identical whenever the runs
are; a measure undefined on some resample has no interval (see
:mod:`shiv.experiments.measures`). It is the interval of its row alone.

Comparison rows (a selector or SHIV against random) have more columns: ``largest_open``, the
largest difference their interval leaves open either way (max(|ci_low|, |ci_high|)); and,
where the row belongs to a family of comparisons (:mod:`shiv.experiments.report.families`:
the equal-budget rows and ``<domain>_shiv_minus_random``), ``family``, ``family_size``, the
family's simultaneous interval ``family_ci_low``, ``family_ci_high`` (the one the Findings'
verdicts rest on) and ``family_largest_open``. Fig. 6's ``fig6_beats_random_<selector>`` rows
belong to no family.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.artifacts import kind_of
from shiv.experiments.io import load_results
from shiv.experiments.measures import largest_open
from shiv.experiments.registry import ARTIFACTS
from shiv.experiments.report.families import comparison_families

COLUMNS = ["artifact", "quantity", "unit", "paper", "ours", "ci_low", "ci_high", "scale"]
#: The comparison rows' columns (NaN elsewhere).
COLUMNS += ["largest_open", "family", "family_size", "family_ci_low", "family_ci_high"]
COLUMNS += ["family_largest_open"]
FAMILY_VALUES = ["family", "family_size", "family_ci_low", "family_ci_high", "family_largest_open"]


def is_comparison(quantity: str) -> bool:
    """Whether a ``summary.csv`` quantity compares a selector (or SHIV) with random."""
    return quantity.endswith("_minus_random") or quantity.startswith("fig6_beats_random_")


def with_families(summary: pd.DataFrame, families: pd.DataFrame) -> pd.DataFrame:
    """``summary`` with the comparison columns: every comparison row's ``largest_open``, and
    its family's columns from ``families``
    (:func:`shiv.experiments.report.families.comparison_families`). A row ``families`` does
    not hold keeps the family columns it has (a ``summary.csv`` re-read without its per-seed
    files), else NaN. Applying it twice changes nothing."""
    out = summary.copy()
    comparison = out["quantity"].astype(str).map(is_comparison)
    out["largest_open"] = [
        largest_open(low, high) if is_cmp else float("nan")
        for low, high, is_cmp in zip(out["ci_low"], out["ci_high"], comparison, strict=True)
    ]
    by_name = families.set_index("comparison") if len(families) else None
    held = out["quantity"].isin(by_name.index) if by_name is not None else None
    for column in FAMILY_VALUES:
        text = column == "family"
        if column in out:
            kept = out[column].where(out[column].notna(), "" if text else float("nan"))
        else:
            kept = pd.Series("" if text else float("nan"), index=out.index)
        if by_name is not None:
            # a family's interval only beside a value: a row this summary did not measure (its
            # sweep not in this reproduction) keeps none, whatever per-seed file is left beside
            fresh = out["quantity"].map(by_name[column]).where(out["ours"].notna())
            kept = kept.where(~held, fresh)
            if text:
                kept = kept.fillna("")
        out[column] = kept.astype(str if text else float)
    return out


def build_summary(
    artifact_dir: str | Path, sweep_dirs: Mapping[str, str | Path], scale: str
) -> pd.DataFrame:
    """Every headline quantity, ours from the artifacts in ``artifact_dir`` and the sweeps,
    with the comparison rows' family-wise intervals from the per-seed files there
    (:func:`with_families`).

    ``sweep_dirs`` maps an artifact name to the directory holding its runs; an artifact
    missing from it (not run, or its sweep failed) gets NaN in ``ours`` and the intervals.
    Each artifact's rows come from its kind (:func:`shiv.experiments.artifacts.kind_of`).
    """
    artifact_dir = Path(artifact_dir)

    def runs(artifact: str) -> pd.DataFrame | None:
        if artifact not in sweep_dirs:
            return None
        try:
            return load_results(sweep_dirs[artifact])
        except FileNotFoundError:
            return None

    rows: list[dict] = []
    for entry in ARTIFACTS:
        directory = artifact_dir if entry.name in sweep_dirs else None
        rows += kind_of(entry).summary_rows(entry, directory, runs(entry.name))
    summary = pd.DataFrame(rows)
    summary["scale"] = scale
    return with_families(summary, comparison_families(artifact_dir))[COLUMNS]


def write_summary(summary: pd.DataFrame, path: str | Path) -> Path:
    """Write ``summary.csv`` atomically."""
    return write_csv_atomic(summary, Path(path))
