"""Fig. 3, 4 and 5: normalised performance against states labelled, DAgger vs SHIV.

``make_learning_curve`` turns a sweep's results into ``<artifact>.csv`` (the mean curves),
``<artifact>_reduction.csv`` (query reduction at matched performance, with a bootstrap
interval over seeds) and ``<artifact>.png``, which is drawn from the CSVs alone.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from shiv.experiments.io import load_results  # noqa: E402
from shiv.experiments.measures import (  # noqa: E402
    bootstrap_reduction,
    learning_curves,
    query_reduction,
)

from shiv.results import save_figure_atomic, write_csv_atomic  # noqa: E402

#: Thresholds at which the reduction is reported besides the artifact's headline one.
THRESHOLDS = (0.95, 0.9, 0.8)
COLOURS = {"dagger": "#1b9e9e", "shiv": "#e6750a"}


def plot_learning_curves(curves_csv: Path, reduction_csv: Path, png_path: Path, title: str) -> Path:
    """Mean normalised performance with standard-error bands, one line per method."""
    curves = pd.read_csv(curves_csv)
    reduction = pd.read_csv(reduction_csv)
    fig, ax = plt.subplots(figsize=(6, 4))
    for method, curve in curves.groupby("method"):
        curve = curve.sort_values("iteration")
        x = curve["states_labeled_mean"]
        y = curve["performance_mean"]
        se = curve["performance_se"]
        colour = COLOURS.get(str(method))
        ax.plot(x, y, marker="o", ms=3, color=colour, label=f"{method} (n={curve['n_runs'].max()})")
        ax.fill_between(x, y - se, y + se, color=colour, alpha=0.2, lw=0)
    ax.axhline(1.0, color="k", ls="--", lw=1, label="supervisor")
    head = reduction.iloc[0]
    if pd.notna(head["reduction"]):
        ax.set_title(
            f"{title}\nSHIV needs {100 * head['reduction']:.0f} % fewer labels "
            f"to reach {head['threshold']:.2f}"
        )
    else:
        ax.set_title(f"{title}\n(a method never reaches {head['threshold']:.2f})")
    ax.set_xlabel("states labelled (online queries)")
    ax.set_ylabel("normalised performance")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return save_figure_atomic(fig, png_path)


def make_learning_curve(
    results_root: str | Path,
    out_dir: str | Path,
    artifact: str,
    title: str,
    headline: float = 0.95,
    n_boot: int = 200,
) -> pd.DataFrame:
    """Aggregate a DAgger-vs-SHIV sweep into the artifact's CSVs and PNG; return reductions.

    The reduction CSV lists the ``headline`` threshold first (SPEC: 0.95), then the others.
    """
    out = Path(out_dir)
    frame = load_results(results_root)
    curves = learning_curves(frame)
    curves_csv = write_csv_atomic(curves, out / f"{artifact}.csv")
    rows = []
    for threshold in (headline, *(t for t in THRESHOLDS if t != headline)):
        row = query_reduction(curves, threshold)
        row["ci_low"], row["ci_high"] = bootstrap_reduction(frame, threshold, n_boot=n_boot)
        row["n_seeds"] = frame["seed"].nunique()
        rows.append(row)
    reduction = pd.DataFrame(rows)
    reduction_csv = write_csv_atomic(reduction, out / f"{artifact}_reduction.csv")
    plot_learning_curves(curves_csv, reduction_csv, out / f"{artifact}.png", title)
    return reduction
