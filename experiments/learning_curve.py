"""Fig. 3, 4 and 5: normalised performance against states labelled, DAgger vs SHIV, with the
random control matched to SHIV's queries per iteration.

``make_learning_curve`` turns a sweep's results into

- ``<artifact>.csv``: the mean curves, one per method (``random`` when the control ran);
- ``<artifact>_reduction.csv``: the headline reduction first (at the highest normalised
  performance both mean curves reach, capped at 0.95, the level in ``threshold``), then the
  paper's thresholds 0.95, 0.9 and 0.8, each with a bootstrap interval over seeds;
- ``<artifact>_reduction_curve.{csv,png}``: the reduction against the threshold, with band;
- ``<artifact>_random.csv``: SHIV minus the matched random control (normalised performance,
  paired by seed, averaged over the online iterations), with its interval;
- ``<artifact>.png``, drawn from the CSVs alone.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    PAPER_THRESHOLDS,
    THRESHOLD_GRID,
    bootstrap_rng,
    can_normalise,
    learning_curves,
    random_control_difference,
    reduction_table,
)

#: The paper's thresholds, reported besides the headline level.
THRESHOLDS = PAPER_THRESHOLDS
COLOURS = {"dagger": "#1b9e9e", "shiv": "#e6750a", "random": "#7a7a7a"}
LEGEND = {"random": "random, as many queries as SHIV"}
METHOD_ORDER = ["dagger", "shiv", "random"]


MARKERS = {"dagger": "o", "shiv": "s", "random": "^"}
#: Drawn first and widest, so a curve lying on another stays visible around it.
WIDTHS = {"dagger": 3.0, "shiv": 1.6, "random": 1.4}


def scale_note(scale: str) -> str:
    """A footer for artifacts below paper scale (they support no claim about the paper)."""
    return (
        f"scale={scale}: a smoke test, too small to compare with the paper"
        if scale != "paper"
        else ""
    )


def plot_learning_curves(
    curves_csv: Path, reduction_csv: Path, png_path: Path, title: str, x: str = "states_labeled"
) -> Path:
    """Mean normalised performance with standard-error bands, one line per method, against
    states labelled (``x="states_labeled"``) or the supervisor's seconds spent labelling
    (``x="supervisor_seconds"``: a person's burden, ``supervisor=human``).

    Where C_base - C_sup is too small to normalise by, the raw cost is drawn instead and the
    title says why. Below paper scale no headline is claimed and a footer names the scale.
    """
    curves = pd.read_csv(curves_csv)
    reduction = pd.read_csv(reduction_csv)
    scale = str(curves["scale"].iloc[0]) if "scale" in curves else "paper"
    first = curves[curves["iteration"] == 0]
    c_base = float(first["cost_mean"].mean())
    c_sup = float(curves["supervisor_cost_mean"].mean())
    normalised = can_normalise(c_base, c_sup) and curves["performance_mean"].notna().any()
    y_col, se_col = (
        ("performance_mean", "performance_se") if normalised else ("cost_mean", "cost_se")
    )
    fig = Figure(figsize=(6, 4.2))
    ax = fig.subplots()
    rank = {m: i for i, m in enumerate(METHOD_ORDER)}
    n_seeds = int(curves["n_runs"].max())
    for method in sorted(curves["method"].unique(), key=lambda m: (rank.get(m, 99), m)):
        curve = curves[curves["method"] == method].sort_values("iteration")
        xs = curve[f"{x}_mean"]
        y = curve[y_col]
        se = curve[se_col]
        colour = COLOURS.get(str(method))
        ls = "--" if method == "random" else "-"
        name = LEGEND.get(str(method), str(method))
        ax.plot(
            xs,
            y,
            marker=MARKERS.get(str(method), "o"),
            ms=4,
            ls=ls,
            lw=WIDTHS.get(str(method), 1.5),
            color=colour,
            label=f"{name} (n={curve['n_runs'].max()})",
        )
        ax.fill_between(xs, y - se, y + se, color=colour, alpha=0.2, lw=0)
    if normalised:
        ax.axhline(1.0, color="k", ls="--", lw=1, label="supervisor")
        ax.set_ylabel("normalised performance")
    else:
        ax.axhline(c_sup, color="k", ls="--", lw=1, label="supervisor")
        ax.set_ylabel("cost of the roll-out (raw)")
    head = reduction.iloc[0]
    if not normalised:
        ax.set_title(
            f"{title}\nraw cost: C_base - C_sup = {c_base - c_sup:.3g} is too small to normalise by"
        )
    elif scale != "paper":
        ax.set_title(f"{title}\n(no headline claimed below paper scale)")
    elif pd.notna(head["reduction"]):
        ax.set_title(
            f"{title}\nSHIV needs {100 * head['reduction']:.0f} % fewer labels "
            f"to reach {head['threshold']:.2f}"
        )
        ax.axhline(head["threshold"], color="0.5", ls=":", lw=1)
    else:
        ax.set_title(f"{title}\n(no level above the D0 policy's that both mean curves reach)")
    ax.set_xlabel(
        "states labelled (online queries)"
        if x == "states_labeled"
        else "supervisor's seconds spent labelling"
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    footer = f"lines: mean over {n_seeds} seeds; bands: +- one standard error"
    if note := scale_note(scale):
        footer += f"\n{note}"
    fig.text(0.01, -0.02, footer, fontsize=7, va="top", ha="left", color="0.3")
    return save_figure_atomic(fig, png_path)


def plot_reduction_curve(curve_csv: Path, reduction_csv: Path, png_path: Path, title: str) -> Path:
    """SHIV's query reduction against the performance threshold, with its 95 % band."""
    curve = pd.read_csv(curve_csv)
    head = pd.read_csv(reduction_csv).iloc[0]
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    x = curve["threshold"]
    ax.plot(x, 100 * curve["reduction"], marker="o", ms=3, color=COLOURS["shiv"])
    ax.fill_between(
        x, 100 * curve["ci_low"], 100 * curve["ci_high"], color=COLOURS["shiv"], alpha=0.2, lw=0
    )
    ax.axhline(0, color="k", lw=1)
    if pd.notna(head["threshold"]):
        ax.axvline(head["threshold"], color="0.5", ls=":", lw=1, label="headline level")
        ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("normalised performance threshold")
    ax.set_ylabel("% fewer labels than DAgger")
    ax.set_title(f"{title}\nquery reduction against the threshold (95 % band over seeds)")
    ax.grid(alpha=0.3)
    return save_figure_atomic(fig, png_path)


def make_learning_curve(
    results_root: str | Path,
    out_dir: str | Path,
    artifact: str,
    title: str,
    n_boot: int = N_BOOT,
    skip_unfinished: bool = False,
) -> pd.DataFrame:
    """Aggregate a DAgger-vs-SHIV(-vs-random) sweep into the artifact's CSVs and PNGs.

    Returns the reduction table (headline first, then the paper's thresholds).
    """
    out = Path(out_dir)
    frame = load_results(results_root, skip_unfinished)
    curves = learning_curves(frame)
    if "scale" in frame:
        curves["scale"] = ",".join(sorted(frame["scale"].astype(str).unique()))
    curves_csv = write_csv_atomic(curves, out / f"{artifact}.csv")
    reduction = reduction_table(
        frame, THRESHOLDS, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_reduction")
    )
    reduction_csv = write_csv_atomic(reduction, out / f"{artifact}_reduction.csv")
    curve = reduction_table(
        frame, THRESHOLD_GRID, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_reduction_curve")
    )
    curve = curve[curve["kind"] == "threshold"].drop(columns="kind")
    curve_csv = write_csv_atomic(curve, out / f"{artifact}_reduction_curve.csv")
    difference = random_control_difference(
        frame, n_boot=n_boot, rng=bootstrap_rng(f"{artifact}_random")
    )
    random = pd.DataFrame([difference])
    write_csv_atomic(random, out / f"{artifact}_random.csv")
    plot_learning_curves(curves_csv, reduction_csv, out / f"{artifact}.png", title)
    if "supervisor_seconds_mean" in curves and curves["supervisor_seconds_mean"].gt(0).any():
        plot_learning_curves(
            curves_csv,
            reduction_csv,
            out / f"{artifact}_vs_supervisor_seconds.png",
            title,
            x="supervisor_seconds",
        )
    plot_reduction_curve(curve_csv, reduction_csv, out / f"{artifact}_reduction_curve.png", title)
    return reduction


__all__ = ["make_learning_curve", "plot_learning_curves", "plot_reduction_curve"]
