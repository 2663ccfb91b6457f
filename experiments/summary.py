"""``summary.csv``: one row per headline quantity of the paper, ours beside the paper's.

Columns ``artifact, quantity, paper, ours, ci_low, ci_high, scale``. The quantities:

- ``{driving,grasping,needle}_query_reduction``: 1 - L_SHIV / L_DAgger at normalised
  performance 0.95 (a fraction), taken with its bootstrap interval from the learning-curve
  artifact's ``<artifact>_reduction.csv``;
- ``fig6_miss_rate_<selector>`` and ``fig6_query_rate_<selector>`` (percent): the mean over
  tracks of the per-track rates;
- ``table1_performance_sigma_<s>`` and ``table1_labels_sigma_<s>``: final normalised
  performance and states labelled for SHIV with bandwidth s.

Every interval is a 95 % percentile bootstrap over seeds with a fixed generator seed, so the
file is identical whenever the runs are.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from shiv.experiments.io import load_results
from shiv.experiments.measures import bootstrap_mean, pad_runs
from shiv.experiments.query_selection_figure import ORDER as FIG6_SELECTORS
from shiv.experiments.reference import paper_values
from shiv.experiments.sigma_table import SIGMA, summarise

from shiv.results import write_csv_atomic

COLUMNS = ["artifact", "quantity", "paper", "ours", "ci_low", "ci_high", "scale"]
LEARNING_CURVES = {
    "fig3_driving": "driving_query_reduction",
    "fig4_grasping": "grasping_query_reduction",
    "fig5_needle": "needle_query_reduction",
}
TABLE1_SIGMAS = (1, 50, 150, 200, 250, 350)
N_BOOT = 1000
NAN = float("nan")


def reduction_rows(artifact: str, artifact_dir: Path | None) -> list[dict]:
    """The headline reduction of a learning-curve artifact (NaN if it was not produced)."""
    paper = float(paper_values()["query_reduction"][artifact])
    row = {"artifact": artifact, "quantity": LEARNING_CURVES[artifact], "paper": paper}
    path = artifact_dir / f"{artifact}_reduction.csv" if artifact_dir is not None else None
    if path is None or not path.is_file():
        return [{**row, "ours": NAN, "ci_low": NAN, "ci_high": NAN}]
    table = pd.read_csv(path)
    head = table.iloc[0]  # the artifact's headline threshold comes first
    ours = float(head["reduction"])
    if ours != ours:
        # The mean curves never reach the threshold: an interval from the bootstrap
        # resamples that happen to reach it would describe a quantity we do not report.
        return [{**row, "ours": NAN, "ci_low": NAN, "ci_high": NAN}]
    return [
        {
            **row,
            "ours": ours,
            "ci_low": float(head["ci_low"]),
            "ci_high": float(head["ci_high"]),
        }
    ]


def fig6_rows(frame: pd.DataFrame | None) -> list[dict]:
    """Miss rate and query rate per selector, in the paper's order."""
    paper = paper_values()["fig6_miss_rate_percent"]
    rows = []
    for measure in ("miss_rate", "query_rate"):
        for name in FIG6_SELECTORS:
            values = (
                frame.loc[frame["selector"] == name, measure]
                if frame is not None
                else pd.Series(dtype=float)
            )
            finite = values.dropna()
            low, high = bootstrap_mean(finite, n_boot=N_BOOT)
            rows.append(
                {
                    "artifact": "fig6_query_selection",
                    "quantity": f"fig6_{measure}_{name}",
                    "paper": float(paper.get(name, NAN)) if measure == "miss_rate" else NAN,
                    "ours": float(finite.mean()) if len(finite) else NAN,
                    "ci_low": low,
                    "ci_high": high,
                }
            )
    return rows


def bootstrap_final_performance(
    frame: pd.DataFrame, n_boot: int = N_BOOT, seed: int = 0
) -> dict[float, tuple[float, float]]:
    """95 % interval of each sigma's mean final normalised performance, resampling tracks.

    Each draw resamples the tracks (seeds) and recomputes the normalisation constants C_base
    and C_sup on the drawn tracks, as :func:`shiv.experiments.measures.with_performance`
    does on the full set; the mean performance is linear in the mean cost, so a draw is
    (C_base - mean final cost) / (C_base - C_sup).
    """
    data = pad_runs(frame, run_keys=[SIGMA, "seed"])
    last = data["iteration"].max()
    base = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
    seeds = base.index.to_numpy()
    sup = data.groupby("seed")["supervisor_cost"].first().reindex(seeds).to_numpy(float)
    final = data[data["iteration"] == last].pivot_table(
        index="seed", columns=SIGMA, values="cost", aggfunc="mean"
    )
    final = final.reindex(seeds)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(seeds), size=(n_boot, len(seeds)))
    c_base = base.to_numpy(float)[picks].mean(axis=1)
    c_sup = sup[picks].mean(axis=1)
    span = c_base - c_sup
    out: dict[float, tuple[float, float]] = {}
    for j, sigma in enumerate(final.columns):
        cost = np.nanmean(final.to_numpy(float)[:, j][picks], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            perf = np.where(span > 0, (c_base - cost) / span, np.nan)
        perf = perf[np.isfinite(perf)]
        if perf.size < 2 or len(seeds) < 2:
            out[float(sigma)] = (NAN, NAN)
        else:
            low, high = np.percentile(perf, [2.5, 97.5])
            out[float(sigma)] = (float(low), float(high))
    return out


def table1_rows(frame: pd.DataFrame | None) -> list[dict]:
    """Final performance and states labelled per sigma of Table I."""
    paper = {float(k): v for k, v in paper_values()["table1"].items()}
    summary = summarise(frame) if frame is not None else pd.DataFrame(columns=["sigma"])
    by_sigma = summary.set_index("sigma")
    perf_ci = bootstrap_final_performance(frame) if frame is not None else {}
    final_labels = pd.DataFrame()
    if frame is not None:
        padded = pad_runs(frame, run_keys=[SIGMA, "seed"])
        final_labels = padded[padded["iteration"] == padded["iteration"].max()]
    rows = []
    for measure, column, index in (
        ("performance", "performance_mean", 0),
        ("labels", "states_labeled_mean", 1),
    ):
        for sigma in TABLE1_SIGMAS:
            s = float(sigma)
            have = s in by_sigma.index
            if measure == "performance":
                low, high = perf_ci.get(s, (NAN, NAN))
            elif have:
                labels = final_labels.loc[final_labels[SIGMA].astype(float) == s, "states_labeled"]
                low, high = bootstrap_mean(labels, n_boot=N_BOOT)
            else:
                low, high = NAN, NAN
            rows.append(
                {
                    "artifact": "table1_sigma_sensitivity",
                    "quantity": f"table1_{measure}_sigma_{sigma}",
                    "paper": float(paper[s][index]) if s in paper else NAN,
                    "ours": float(by_sigma.loc[s, column]) if have else NAN,
                    "ci_low": low,
                    "ci_high": high,
                }
            )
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
    for artifact in LEARNING_CURVES:
        rows += reduction_rows(artifact, artifact_dir if artifact in sweep_dirs else None)
    rows += fig6_rows(runs("fig6_query_selection"))
    rows += table1_rows(runs("table1_sigma_sensitivity"))
    summary = pd.DataFrame(rows)
    summary["scale"] = scale
    return summary[COLUMNS]


def write_summary(summary: pd.DataFrame, path: str | Path) -> Path:
    """Write ``summary.csv`` atomically."""
    return write_csv_atomic(summary, Path(path))
