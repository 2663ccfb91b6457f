"""``summary.csv``: one row per headline quantity of the paper, ours beside the paper's.

Columns ``artifact, quantity, unit, paper, ours, ci_low, ci_high, scale``. The quantities, their
units and the paper's values come from the registry
(:meth:`shiv.experiments.registry.Artifact.quantities`):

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

Every interval is a 95 % percentile interval of ``scipy.stats.bootstrap`` over seeds, each
from its own generator derived from the reproduction's seed and the quantity's name
(:func:`shiv.experiments.measures.bootstrap_rng`), so the file is identical whenever the runs
are; a measure undefined on some resample has no interval (see
:mod:`shiv.experiments.measures`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from shiv.atomic import write_csv_atomic
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    bootstrap_mean,
    bootstrap_rng,
    pad_runs,
    seed_bootstrap,
)
from shiv.experiments.query_selection_figure import random_advantage
from shiv.experiments.registry import ARTIFACTS, BY_NAME, PAPER_THRESHOLDS, Quantity
from shiv.experiments.sigma_table import SIGMA, summarise

COLUMNS = ["artifact", "quantity", "unit", "paper", "ours", "ci_low", "ci_high", "scale"]
NAN = float("nan")


def _row(artifact: str, quantity: Quantity, ours: float, low: float, high: float) -> dict:
    """A row of ``summary.csv`` for ``quantity`` of ``artifact`` (the scale is added last)."""
    return {
        "artifact": artifact,
        "quantity": quantity.name,
        "unit": quantity.unit,
        "paper": quantity.paper,
        "ours": ours,
        "ci_low": low,
        "ci_high": high,
    }


def _reduction_value(row: pd.Series) -> tuple[float, float, float]:
    """(reduction, ci_low, ci_high); no interval without a point estimate."""
    ours = float(row["reduction"])
    if ours != ours:
        # The mean curves never reach the threshold: an interval from the bootstrap
        # resamples that happen to reach it would describe a quantity we do not report.
        return NAN, NAN, NAN
    return ours, float(row["ci_low"]), float(row["ci_high"])


def reduction_rows(artifact: str, artifact_dir: Path | None) -> list[dict]:
    """The headline reduction of a learning-curve artifact (NaN if it was not produced), its
    level, the reduction at the paper's thresholds, and SHIV against the random control."""
    head_q, level_q, *at_q, random_q = BY_NAME[artifact].quantities()
    path = artifact_dir / f"{artifact}_reduction.csv" if artifact_dir is not None else None
    if path is None or not path.is_file():
        return [_row(artifact, q, NAN, NAN, NAN) for q in (head_q, level_q, *at_q, random_q)]
    table = pd.read_csv(path)
    head = table.iloc[0]  # the headline level comes first
    rows = [
        _row(artifact, head_q, *_reduction_value(head)),
        _row(artifact, level_q, float(head["threshold"]), NAN, NAN),
    ]
    rest = table[table["kind"] == "threshold"] if "kind" in table else table.iloc[1:]
    by_threshold = rest.set_index("threshold")
    for t, quantity in zip(PAPER_THRESHOLDS, at_q, strict=True):
        if t in by_threshold.index:
            rows.append(_row(artifact, quantity, *_reduction_value(by_threshold.loc[t])))
        else:
            rows.append(_row(artifact, quantity, NAN, NAN, NAN))
    random_path = artifact_dir / f"{artifact}_random.csv"
    if random_path.is_file():
        r = pd.read_csv(random_path).iloc[0]
        values = (float(r["difference"]), float(r["ci_low"]), float(r["ci_high"]))
        rows.append(_row(artifact, random_q, *values))
    else:
        rows.append(_row(artifact, random_q, NAN, NAN, NAN))
    return rows


def fig6_rows(frame: pd.DataFrame | None) -> list[dict]:
    """Miss rate and query rate per selector in the paper's order, then the random control's
    expected miss rate at each selector's query rate and the selector's advantage over it."""
    entry = BY_NAME["fig6_query_selection"]
    rows = []
    for quantity in entry.quantities():
        measure, name = quantity.measure, quantity.of
        if frame is None:
            values = pd.Series(dtype=float)
        else:
            cell = frame[frame["selector"] == name]
            if measure == "random_miss_rate":
                values = 100.0 - cell["query_rate"]
            elif measure == "beats_random":
                values = random_advantage(cell)
            else:
                values = cell[measure]
        finite = values.dropna()
        low, high = bootstrap_mean(finite, bootstrap_rng(quantity.name))
        rows.append(
            _row(entry.name, quantity, float(finite.mean()) if len(finite) else NAN, low, high)
        )
    return rows


def bootstrap_final_performance(
    frame: pd.DataFrame, rng: np.random.Generator, n_boot: int = N_BOOT
) -> dict[float, tuple[float, float]]:
    """95 % interval of each sigma's mean final normalised performance, resampling tracks.

    Each resample draws tracks (seeds) and recomputes the normalisation constants C_base and
    C_sup on the drawn tracks, as :func:`shiv.experiments.measures.with_performance` does on
    the full set; the mean performance is linear in the mean cost, so a resample's value is
    (C_base - mean final cost) / (C_base - C_sup), undefined (and the interval NaN, see
    :mod:`shiv.experiments.measures`) where C_base - C_sup is not positive.
    """
    data = pad_runs(frame, run_keys=[SIGMA, "seed"])
    last = data["iteration"].max()
    base_by_seed = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
    seeds = base_by_seed.index.to_numpy()
    base = base_by_seed.to_numpy(float)
    sup = data.groupby("seed")["supervisor_cost"].first().reindex(seeds).to_numpy(float)
    final = data[data["iteration"] == last].pivot_table(
        index="seed", columns=SIGMA, values="cost", aggfunc="mean"
    )
    costs = final.reindex(seeds).to_numpy(float)

    def statistic(picked: np.ndarray) -> np.ndarray:
        c_base = base[picked].mean()
        span = c_base - sup[picked].mean()
        with np.errstate(all="ignore"):
            cost = np.nanmean(costs[picked], axis=0)
            return (c_base - cost) / span if span > 0 else np.full(cost.shape, np.nan)

    lows, highs, _ = seed_bootstrap(statistic, len(seeds), rng, n_boot)
    return {
        float(sigma): (float(low), float(high))
        for sigma, low, high in zip(final.columns, lows, highs, strict=True)
    }


def table1_rows(frame: pd.DataFrame | None) -> list[dict]:
    """Final performance and states labelled per sigma of Table I (the sigmas its sweep runs)."""
    entry = BY_NAME["table1_sigma_sensitivity"]
    summary = summarise(frame) if frame is not None else pd.DataFrame(columns=["sigma"])
    by_sigma = summary.set_index("sigma")
    perf_ci = (
        bootstrap_final_performance(frame, bootstrap_rng("table1_performance"))
        if frame is not None
        else {}
    )
    final_labels = pd.DataFrame()
    if frame is not None:
        padded = pad_runs(frame, run_keys=[SIGMA, "seed"])
        final_labels = padded[padded["iteration"] == padded["iteration"].max()]
    rows = []
    for quantity in entry.quantities():
        measure, s = quantity.measure, float(quantity.of)
        have = s in by_sigma.index
        if measure == "performance":
            low, high = perf_ci.get(s, (NAN, NAN))
        elif have:
            labels = final_labels.loc[final_labels[SIGMA].astype(float) == s, "states_labeled"]
            low, high = bootstrap_mean(labels, bootstrap_rng(quantity.name))
        else:
            low, high = NAN, NAN
        column = "performance_mean" if measure == "performance" else "states_labeled_mean"
        ours = float(by_sigma.loc[s, column]) if have else NAN
        rows.append(_row(entry.name, quantity, ours, low, high))
    return rows


def build_summary(
    artifact_dir: str | Path, sweep_dirs: Mapping[str, str | Path], scale: str
) -> pd.DataFrame:
    """Every headline quantity, ours from the artifacts in ``artifact_dir`` and the sweeps.

    ``sweep_dirs`` maps an artifact name to the directory holding its runs; an artifact
    missing from it (not run, or its sweep failed) gets NaN in ``ours`` and the intervals.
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
        if entry.kind == "learning_curve":
            directory = artifact_dir if entry.name in sweep_dirs else None
            rows += reduction_rows(entry.name, directory)
        elif entry.kind == "query_selection":
            rows += fig6_rows(runs(entry.name))
        else:
            rows += table1_rows(runs(entry.name))
    summary = pd.DataFrame(rows)
    summary["scale"] = scale
    return summary[COLUMNS]


def write_summary(summary: pd.DataFrame, path: str | Path) -> Path:
    """Write ``summary.csv`` atomically."""
    return write_csv_atomic(summary, Path(path))
