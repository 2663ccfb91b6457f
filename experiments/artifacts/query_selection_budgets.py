"""Fig. 6 at equal budgets: each selector's highest-scoring q % of a roll-out's states against
random asking as many (the runs' ``miss_at_budget_<q>`` columns).

A random selector asking q % of the states misses 100 - q % of the truly risky ones in
expectation, so a selector's miss rate at budget q says whether its *ranking* finds risky
states better than chance, which its own-rule miss rate alone cannot. Per selector and
budget: the mean over tracks with its standard error (the curves' CSV and figure), the area
under the miss curve over the budgets (``miss_auc``), and at :data:`EQUAL_BUDGETS` the
advantage over random, each with a bootstrap interval over tracks.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from shiv.app.query_selection import BUDGETS, budget_column
from shiv.atomic import save_figure_atomic
from shiv.experiments.artifacts.style import label as selector_label
from shiv.experiments.measures import standard_error, verdict_against
from shiv.experiments.numbers import fmt
from shiv.experiments.registry import BY_NAME, NAN, Artifact, Quantity, Selector
from shiv.params import is_finite_number

#: The selectors in the paper's order of bars, with its miss rates (the registry's entry).
SELECTORS = BY_NAME["fig6_query_selection"].selectors
#: The random control's name: it flags a share q of the states whatever they are.
RANDOM = "random"

#: How each selector is labelled; the random control besides the compared selectors.
#: The budgets (percent of the roll-out's states) at which ``summary.csv`` gives every
#: selector's miss rate; each is one of the runs' :data:`shiv.app.query_selection.BUDGETS`.
EQUAL_BUDGETS: tuple[int, ...] = (5, 10, 20)

#: The file stem suffix of the equal-budget curves (``<artifact>_curves.{csv,png}``).
CURVES_SUFFIX = "_curves"


def budget_misses(cell: pd.DataFrame) -> pd.DataFrame:
    """Per track (row) of one selector: its miss rate (%) at each budget of
    :data:`shiv.app.query_selection.BUDGETS`, columns named by the budget (NaN where the runs
    predate the budget columns)."""
    return pd.DataFrame(
        {q: cell.get(budget_column(q), np.nan) for q in BUDGETS},
        index=cell.index,
        dtype=float,
    )


def miss_auc(cell: pd.DataFrame) -> pd.Series:
    """Per track: the mean miss rate (%) over the budgets, each budget weighing the same (a
    summary of the whole miss-against-budget curve; lower is better). NaN for a track without
    a truly risky state or without the budget columns."""
    return budget_misses(cell).mean(axis=1, skipna=False)


def budget_tracks(frame: pd.DataFrame) -> int:
    """How many tracks measured the budgets: those with a truly risky state (where a miss
    rate, and so random's expected one, is defined) and the budget columns."""
    column = budget_column(BUDGETS[-1])
    return int(frame.loc[frame[column].notna(), "seed"].nunique()) if column in frame else 0


def random_values(frame: pd.DataFrame, value: float) -> pd.Series:
    """The random control's ``value`` once per track of :func:`budget_tracks` (random's
    expected miss rate is the same on every track)."""
    return pd.Series(np.full(budget_tracks(frame), value), dtype=float)


def budget_curves(
    frame: pd.DataFrame, selectors: Mapping[str, Selector] = SELECTORS
) -> pd.DataFrame:
    """Per selector (the compared ones in the bars' order, then others, then random) and
    budget: mean and standard error over tracks of the miss rate (%) at that budget.

    Random's rows are its expectation, 100 - q; runs of a ``random`` selector (if the
    comparison was given one) are left out here, as ranking by its scores is a random order
    whose curve is that expectation plus noise."""
    rank = {name: i for i, name in enumerate(selectors)}
    measured = [n for n in frame["selector"].unique() if n != RANDOM]
    names = sorted(measured, key=lambda n: (rank.get(n, len(rank)), n))
    rows = []
    for name in names:
        misses = budget_misses(frame[frame["selector"] == name])
        for q in BUDGETS:
            values = misses[q].dropna()
            mean = float(values.mean()) if len(values) else np.nan
            rows.append(
                {
                    "selector": name,
                    "budget": q,
                    "miss_mean": mean,
                    "miss_se": standard_error(values),
                    "n_trials": len(values),
                }
            )
    n_random = budget_tracks(frame)
    for q in BUDGETS:
        rows.append(
            {
                "selector": RANDOM,
                "budget": q,
                "miss_mean": 100.0 - q,
                "miss_se": 0.0,
                "n_trials": n_random,
            }
        )
    return pd.DataFrame(rows, columns=["selector", "budget", "miss_mean", "miss_se", "n_trials"])


def _budget_panel(
    ax: Axes,
    curves: pd.DataFrame,
    summary: pd.DataFrame,
    names: list[str],
    colour: dict[str, object],
) -> None:
    """One panel of :func:`plot_budget_curves`: ``names``' lines, bands and own-rule points."""
    for name in names:
        line = curves[(curves["selector"] == name) & curves["miss_mean"].notna()]
        label = selector_label(name)
        if len(line):
            mean, se = line["miss_mean"].to_numpy(float), line["miss_se"].to_numpy(float)
            ax.plot(line["budget"], mean, marker=".", color=colour[name], label=label)
            ax.fill_between(line["budget"], mean - se, mean + se, color=colour[name], alpha=0.12)
        own = summary[summary["selector"] == name]
        if len(own) and own["miss_rate_mean"].notna().all():
            ax.errorbar(
                own["query_rate_mean"],
                own["miss_rate_mean"],
                xerr=own["query_rate_se"],
                yerr=own["miss_rate_se"],
                fmt="*",
                markersize=13,
                markeredgecolor="k",
                color=colour[name],
                ecolor=colour[name],
                label=None if len(line) else f"{label} (own rule)",
            )
    ax.plot([0, 100], [100, 0], "k--", label="random (100 - q)")
    ax.plot([], [], "*", color="0.6", markeredgecolor="k", markersize=13, label="own rule")
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 105)
    ax.set_xlabel("query budget q: % of roll-out states asked (highest scores first)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")


def plot_budget_curves(curves_path: Path, summary_path: Path, png_path: Path) -> Path:
    """Miss rate against query budget, one line per selector with +- one standard error bands
    over tracks, random's line 100 - q, and each selector's own operating point (its query
    rate and miss rate at its own rule, from the bars' summary CSV). The selectors the paper
    has a bar of are drawn in one panel; the others (the peers' gates) in a second, with SHIV
    again for reference, so that no panel holds more than six lines."""
    curves = pd.read_csv(curves_path)
    summary = pd.read_csv(summary_path)
    names = [n for n in dict.fromkeys(curves["selector"]) if n != RANDOM]
    colour = {name: colormaps["tab10"](i % 10) for i, name in enumerate(names)}
    paper = set(summary.loc[summary["paper_miss_rate"].notna(), "selector"])
    panels = [("the paper's selectors", [n for n in names if n in paper])]
    if others := [n for n in names if n not in paper]:
        reference = [n for n in ("shiv",) if n in paper]
        panels.append(
            (
                "the peers' gates" + (", SHIV for reference" if reference else ""),
                [*reference, *others],
            )
        )
    if not panels[0][1]:
        panels = panels[1:] or [("selectors", [])]
    fig = Figure(figsize=(6.5 * len(panels), 5.2))
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    n = int(curves["n_trials"].max()) if len(curves) else 0
    for ax, (title, members) in zip(axes, panels, strict=True):
        _budget_panel(ax, curves, summary, members, colour)
        ax.set_title(f"{title} ({n} tracks)", fontsize=10)
    axes[0].set_ylabel("% of truly risky states not asked")
    fig.suptitle("Fig. 6 at equal budgets: missed risky states against query budget")
    footer = (
        "lines: mean over tracks; bands: +- one standard error; stars: each selector's own "
        "rule (its query rate and miss rate, +- one standard error)"
    )
    if "scale" in summary and (scale := str(summary["scale"].iloc[0])) != "paper":
        footer += f"\nscale={scale}: a smoke test, too small to compare with the paper"
    fig.text(0.01, -0.02, footer, fontsize=7, va="top", ha="left", color="0.3")
    return save_figure_atomic(fig, png_path)


#: The measure of a selector's mean miss rate over the budgets.
MISS_AUC = "miss_auc"


def budget_quantities(entry: Artifact) -> list[Quantity]:
    """The equal-budget rows of ``summary.csv``: every selector's (and random's) mean miss
    rate over the budgets, then the miss rates at each of :data:`EQUAL_BUDGETS`."""
    names = [*entry.selectors, RANDOM]
    rows = [Quantity(f"{entry.prefix}_miss_auc_{n}", "percent", NAN, MISS_AUC, n) for n in names]
    for b in EQUAL_BUDGETS:
        rows += [
            Quantity(f"{entry.prefix}_equal_budget_{b}_{n}", "percent", NAN, budget_column(b), n)
            for n in names
        ]
    return rows


def _interval(row: pd.Series) -> str:
    """`` [low, high]`` of a ``summary.csv`` row in percent, or '' without an interval."""
    if not (is_finite_number(row["ci_low"]) and is_finite_number(row["ci_high"])):
        return ""
    return f" [{row['ci_low']:.1f}, {row['ci_high']:.1f}]"


def equal_budget_sentence(
    rows: pd.DataFrame, entry: Artifact = BY_NAME["fig6_query_selection"]
) -> str:
    """The selectors at equal budgets: each one's mean miss rate over the budgets against
    random's, and which selector misses fewest at each of :data:`EQUAL_BUDGETS` ('' if the
    runs have no budget columns)."""
    by_name = rows.set_index("quantity")
    p = entry.prefix
    random_auc = (
        by_name.loc[f"{p}_miss_auc_{RANDOM}"] if f"{p}_miss_auc_{RANDOM}" in by_name.index else None
    )
    if random_auc is None or not is_finite_number(random_auc["ours"]):
        return ""
    aucs = []
    for name in entry.selectors:
        row = by_name.loc[f"{p}_miss_auc_{name}"]
        if not is_finite_number(row["ours"]):
            continue
        label = selector_label(name)
        low, high = random_auc["ours"] - row["ci_high"], random_auc["ours"] - row["ci_low"]
        aucs.append(
            f"{label} {fmt(row['ours'], 'percent')}{_interval(row)} "
            f"({verdict_against(low, high, label, 'random')})"
        )
    best = []
    for b in EQUAL_BUDGETS:
        cells = {
            name: by_name.loc[f"{p}_equal_budget_{b}_{name}"]["ours"] for name in entry.selectors
        }
        cells = {name: v for name, v in cells.items() if is_finite_number(v)}
        if cells:
            name = min(cells, key=cells.__getitem__)
            best.append(
                f"at {b} % {selector_label(name)} misses {fmt(cells[name], 'percent')} "
                f"(random {fmt(100.0 - b, 'percent')})"
            )
    budgets = f"{BUDGETS[0]}-{BUDGETS[-1]} %"
    return (
        f"At equal budgets (each selector asks its highest-scoring states; the miss rate "
        f"averaged over budgets of {budgets} of the roll-out's states, lower is better, 95 % "
        f"interval over tracks): " + "; ".join(aucs) + f"; random "
        f"{fmt(random_auc['ours'], 'percent')}. Fewest missed: " + "; ".join(best) + "."
    )
