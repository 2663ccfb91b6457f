"""Table I: SHIV's sensitivity to the bandwidth sigma (driving, 6 iterations)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from shiv.atomic import write_csv_atomic, write_text_atomic
from shiv.experiments.io import load_results
from shiv.experiments.measures import pad_runs, standard_error, with_performance
from shiv.experiments.registry import BY_NAME

SIGMA = "method.sigma"


def summarise(frame: pd.DataFrame) -> pd.DataFrame:
    """Per sigma: final normalised performance and states labelled, mean and standard error.

    Normalisation constants are shared by every sigma (the same tracks, and iteration 0 does
    not depend on sigma).
    """
    data = with_performance(pad_runs(frame, run_keys=[SIGMA, "seed"]))
    final = data[data["iteration"] == data["iteration"].max()]
    paper = BY_NAME["table1_sigma_sensitivity"].paper_table
    rows = []
    for sigma, cell in final.groupby(SIGMA):
        n = len(cell)
        ref = paper.get(float(sigma), (np.nan, np.nan))
        rows.append(
            {
                "sigma": float(sigma),
                "n_tracks": n,
                "performance_mean": cell["performance"].mean(),
                "performance_se": standard_error(cell["performance"]),
                "states_labeled_mean": cell["states_labeled"].mean(),
                "states_labeled_se": standard_error(cell["states_labeled"]),
                "paper_performance": ref[0],
                "paper_states_labeled": ref[1],
            }
        )
    return pd.DataFrame(rows).sort_values("sigma").reset_index(drop=True)


def to_markdown(summary: pd.DataFrame) -> str:
    """Table I as Markdown, ours beside the paper's."""
    lines = [
        "| sigma | normalised performance (ours) | paper | states labelled (ours) | paper |",
        "|---:|---:|---:|---:|---:|",
    ]
    for row in summary.itertuples():
        lines.append(
            f"| {row.sigma:g} | {row.performance_mean:.2f} ± {row.performance_se:.2f} "
            f"| {row.paper_performance:.2f} | {row.states_labeled_mean:.0f} ± "
            f"{row.states_labeled_se:.0f} | {row.paper_states_labeled:.0f} |"
        )
    n = int(summary["n_tracks"].max()) if len(summary) else 0
    lines.append("")
    lines.append(f"Mean ± standard error over {n} tracks; final iteration of each run.")
    return "\n".join(lines) + "\n"


def make_sigma_table(
    results_root: str | Path, out_dir: str | Path, skip_unfinished: bool = False
) -> pd.DataFrame:
    """Aggregate the Table I sweep into ``table1_sigma_sensitivity.{csv,md}``."""
    out = Path(out_dir)
    summary = summarise(load_results(results_root, skip_unfinished))
    write_csv_atomic(summary, out / "table1_sigma_sensitivity.csv")
    write_text_atomic(to_markdown(summary), out / "table1_sigma_sensitivity.md")
    return summary
