"""A run's results: the tidy CSV's name and the PNG drawn from that CSV (written atomically
through :mod:`shiv.atomic`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from shiv.atomic import save_figure_atomic

RESULTS_FILE = "results.csv"


def plot_run(csv_path: Path, png_path: Path) -> Path:
    """Cost of each iteration's policy against the states labelled so far, from the CSV."""
    frame = pd.read_csv(csv_path)
    fig = Figure(figsize=(5.5, 3.8))
    ax = fig.subplots()
    ax.plot(frame["states_labeled"], frame["cost"], marker="o", label=str(frame["method"].iloc[0]))
    ax.axhline(frame["supervisor_cost"].iloc[0], color="k", ls="--", lw=1, label="supervisor")
    ax.set_xlabel("states labelled (online queries)")
    ax.set_ylabel("cost of the roll-out")
    ax.set_title(f"{frame['domain'].iloc[0]}, seed {frame['seed'].iloc[0]}")
    ax.legend()
    ax.grid(alpha=0.3)
    return save_figure_atomic(fig, png_path)
