"""Writing a run's results: a tidy CSV written atomically and a PNG drawn from that CSV."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

RESULTS_FILE = "results.csv"


def write_csv_atomic(frame: pd.DataFrame, path: Path) -> Path:
    """Write ``frame`` to ``path`` through a temporary file and a rename.

    A crash or a kill mid-write leaves either the previous file or none, never a truncated
    CSV that a later aggregation would read as finished.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as handle:
            frame.to_csv(handle, index=False)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def save_figure_atomic(fig: plt.Figure, path: Path) -> Path:
    """Save a matplotlib figure as PNG through a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def plot_run(csv_path: Path, png_path: Path) -> Path:
    """Cost of each iteration's policy against the states labelled so far, from the CSV."""
    frame = pd.read_csv(csv_path)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(frame["states_labeled"], frame["cost"], marker="o", label=str(frame["method"].iloc[0]))
    ax.axhline(frame["supervisor_cost"].iloc[0], color="k", ls="--", lw=1, label="supervisor")
    ax.set_xlabel("states labelled (online queries)")
    ax.set_ylabel("cost of the roll-out")
    ax.set_title(f"{frame['domain'].iloc[0]}, seed {frame['seed'].iloc[0]}")
    ax.legend()
    ax.grid(alpha=0.3)
    return save_figure_atomic(fig, png_path)
