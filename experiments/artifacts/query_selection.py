"""Fig. 6: truly risky states each selector calls safe, and the share of states it flags.

Beside each selector's miss rate stands the random control's expected miss rate at that
selector's query rate: a random selector flagging a share q of the roll-out's states misses
100 (1 - q) % of the risky ones in expectation. ``beats_random_*`` is the per-track
(random's expected miss - the selector's miss), averaged over tracks, with a bootstrap
interval over tracks; positive means the selector finds risky states better than chance.
The ``flag_*`` columns split the query rate by what made the selector flag (percent of the
roll-out's states, as ``query_rate``).

Beside the paper's bars, a second figure compares the selectors at equal budgets: the miss rate
when each selector asks its q % highest-scoring roll-out states (the runs' ``miss_at_budget_<q>``
columns), against q, with random's line 100 - q and each selector's own operating point (its
query rate and miss rate at its own rule). ``fig6_miss_auc_<selector>`` is a track's mean miss
rate over the budgets, averaged over tracks (lower is better; random's is the mean of 100 - q),
and ``fig6_equal_budget_<b>_<selector>`` the miss rate at budget b.

:class:`QuerySelectionKind` is the kind's strategy: those files, the ``summary.csv`` rows
computed from the runs, the REPORT sentence and (no ablation reads it) its ablation cells.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from hydra.utils import get_class
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from shiv.app.config import METHOD_SCHEMAS
from shiv.app.query_selection import BUDGETS, budget_column
from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.experiments.artifacts.kind import ArtifactKind
from shiv.experiments.artifacts.style import label as selector_label
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    bootstrap_mean,
    bootstrap_rng,
    standard_error,
    verdict_against,
)
from shiv.experiments.numbers import fmt, points
from shiv.experiments.registry import BY_NAME, NAN, Artifact, Quantity, Selector, Unit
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


def _flag_labels() -> dict[str, str]:
    """Each ``flag_<reason>`` column's label, from the selector classes' ``flag_labels``:
    the Fig. 6 selectors' reasons in the order of bars, then every other selector's."""
    names = [*SELECTORS, *(name for name in METHOD_SCHEMAS if name not in SELECTORS)]
    labels: dict[str, str] = {}
    for name in names:
        cls = get_class(METHOD_SCHEMAS[name]._target_)
        for reason, label in zip(cls.flag_reasons, cls.flag_labels, strict=True):
            labels.setdefault(f"flag_{reason}", label)
    return labels


#: What made a selector flag a state, as the runs' ``flag_*`` columns name it.
FLAG_LABELS = _flag_labels()


def flag_columns(frame: pd.DataFrame) -> list[str]:
    """The ``flag_*`` columns of ``frame``, known ones in :data:`FLAG_LABELS`' order first."""
    present = [c for c in frame.columns if c.startswith("flag_")]
    known = [c for c in FLAG_LABELS if c in present]
    return known + sorted(set(present) - set(known))


def random_advantage(cell: pd.DataFrame) -> pd.Series:
    """Per track: random's expected miss rate at this query rate minus the selector's (%)."""
    return (100.0 - cell["query_rate"]) - cell["miss_rate"]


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


def summarise(frame: pd.DataFrame, selectors: Mapping[str, Selector] = SELECTORS) -> pd.DataFrame:
    """Per selector: mean and standard error over trials of miss rate and query rate (%),
    beside the paper's miss rates of ``selectors`` (its bars, in the paper's order)."""
    rows = []
    for name, cell in frame.groupby("selector"):
        n = len(cell)
        miss = cell["miss_rate"].dropna()
        rows.append(
            {
                "selector": name,
                "n_trials": n,
                "miss_rate_mean": miss.mean(),
                "miss_rate_se": standard_error(miss),
                "query_rate_mean": cell["query_rate"].mean(),
                "query_rate_se": standard_error(cell["query_rate"]),
                "truly_risky_share_mean": (100 * cell["n_truly_risky"] / cell["n_states"]).mean(),
                "paper_miss_rate": selectors[name].paper_miss_rate if name in selectors else np.nan,
                "paper_miss_rate_se": (
                    selectors[name].paper_miss_rate_se if name in selectors else np.nan
                ),
            }
        )
        advantage = random_advantage(cell).dropna()
        random_miss = (100.0 - cell["query_rate"]).loc[advantage.index]
        # The stream of the summary's row of the same quantity: one interval, two files.
        low, high = bootstrap_mean(advantage, bootstrap_rng(f"fig6_beats_random_{name}"))
        rows[-1].update(
            {
                "random_miss_rate_mean": random_miss.mean() if len(random_miss) else np.nan,
                "random_miss_rate_se": standard_error(random_miss),
                "beats_random_mean": advantage.mean() if len(advantage) else np.nan,
                "beats_random_ci_low": low,
                "beats_random_ci_high": high,
            }
        )
        for column in flag_columns(frame):
            rows[-1][f"{column}_mean"] = cell[column].mean()
    summary = pd.DataFrame(rows)
    if "scale" in frame:
        summary["scale"] = ",".join(sorted(frame["scale"].astype(str).unique()))
    rank = {name: i for i, name in enumerate(selectors)}
    return summary.sort_values("selector", key=lambda s: s.map(rank).fillna(len(rank))).reset_index(
        drop=True
    )


def plot_query_selection(csv_path: Path, png_path: Path) -> Path:
    """Miss rates (ours, random at the same query rate, paper) and the query rate split by
    what made each selector flag, drawn from the summary CSV."""
    summary = pd.read_csv(csv_path)
    labels = [selector_label(s) for s in summary["selector"]]
    x = np.arange(len(summary))
    fig = Figure(figsize=(11, 4.2))
    left, right = fig.subplots(1, 2)
    width = 0.27
    left.bar(
        x - width, summary["miss_rate_mean"], width, yerr=summary["miss_rate_se"], label="ours"
    )
    if "random_miss_rate_mean" in summary:
        left.bar(
            x,
            summary["random_miss_rate_mean"],
            width,
            yerr=summary["random_miss_rate_se"],
            color="white",
            edgecolor="0.3",
            hatch="//",
            label="random at the same query rate",
        )
    left.bar(
        x + width,
        summary["paper_miss_rate"],
        width,
        yerr=summary["paper_miss_rate_se"],
        color="0.7",
        label="paper",
    )
    left.set_ylabel("% of truly risky states called safe")
    left.set_title(f"Fig. 6: missed risky states ({int(summary['n_trials'].max())} tracks)")
    left.set_ylim(0, 125)  # room above 100 % for the legend
    left.legend(fontsize=7, ncol=3, loc="upper center")
    flags = [c for c in summary.columns if c.startswith("flag_") and c.endswith("_mean")]
    flags = [c for c in flags if summary[c].notna().any()]
    if flags:
        bottom = np.zeros(len(summary))
        colours = colormaps["tab10"]
        for i, column in enumerate(flags):
            share = summary[column].fillna(0.0).to_numpy(float)
            name = column.removesuffix("_mean")
            right.bar(
                x, share, 0.5, bottom=bottom, color=colours(i), label=FLAG_LABELS.get(name, name)
            )
            bottom += share
        right.errorbar(
            x, summary["query_rate_mean"], yerr=summary["query_rate_se"], fmt="none", ecolor="k"
        )
        right.set_ylim(0, 1.45 * max(float(np.nanmax(bottom)), 1.0))
        right.legend(
            fontsize=7, title="flagged because", title_fontsize=7, ncol=2, loc="upper left"
        )
    else:
        right.bar(
            x, summary["query_rate_mean"], 0.5, yerr=summary["query_rate_se"], color="#e6750a"
        )
    right.set_ylabel("% of roll-out states flagged risky")
    right.set_title("query rate (flagging everything misses nothing)")
    for ax in (left, right):
        ax.set_xticks(x, labels, rotation=20, ha="right")
        ax.grid(axis="y", alpha=0.3)
    footer = (
        f"bars: mean over {int(summary['n_trials'].max())} tracks; error bars: +- one "
        "standard error (the paper's: its reported standard errors)"
    )
    if "scale" in summary and (scale := str(summary["scale"].iloc[0])) != "paper":
        footer += f"\nscale={scale}: a smoke test, too small to compare with the paper"
    fig.text(0.01, -0.1, footer, fontsize=7, va="top", ha="left", color="0.3")
    return save_figure_atomic(fig, png_path)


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


def make_query_selection(
    results_root: str | Path,
    out_dir: str | Path,
    skip_unfinished: bool = False,
    entry: Artifact = BY_NAME["fig6_query_selection"],
) -> pd.DataFrame:
    """Aggregate a query-selection sweep into ``<entry.name>.{csv,png}`` (the bars) and
    ``<entry.name>_curves.{csv,png}`` (miss rate against budget), Fig. 6's by default."""
    out = Path(out_dir)
    frame = load_results(results_root, skip_unfinished)
    summary = summarise(frame, entry.selectors)
    csv_path = write_csv_atomic(summary, out / f"{entry.name}.csv")
    plot_query_selection(csv_path, out / f"{entry.name}.png")
    stem = f"{entry.name}{CURVES_SUFFIX}"
    curves_path = write_csv_atomic(budget_curves(frame, entry.selectors), out / f"{stem}.csv")
    plot_budget_curves(curves_path, csv_path, out / f"{stem}.png")
    return summary


# --- summary.csv rows and the REPORT sentence ---------------------------------------------

#: Each measure of a selector in ``summary.csv``, with its unit.
MEASURES: dict[str, Unit] = {
    "miss_rate": "percent",
    "query_rate": "percent",
    "random_miss_rate": "percent",
    "beats_random": "percentage points",
}


#: The measure of a selector's mean miss rate over the budgets.
MISS_AUC = "miss_auc"


def random_miss(measure: str) -> float:
    """The random control's expected miss rate (%) for ``measure``: 100 - q at budget q, and
    its mean over the budgets for :data:`MISS_AUC`."""
    if measure == MISS_AUC:
        return float(np.mean([100.0 - q for q in BUDGETS]))
    return 100.0 - {budget_column(q): q for q in BUDGETS}[measure]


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


def fig6_rows(
    frame: pd.DataFrame | None, entry: Artifact = BY_NAME["fig6_query_selection"]
) -> list[dict]:
    """Miss rate and query rate per selector in the paper's order, then the random control's
    expected miss rate at each selector's query rate and the selector's advantage over it, then
    the equal-budget rows (:func:`budget_quantities`)."""
    rows = []
    for quantity in QUERY_SELECTION.quantities(entry):
        measure, name = quantity.measure, quantity.of
        if frame is None:
            values = pd.Series(dtype=float)
        else:
            cell = frame[frame["selector"] == name]
            if name == RANDOM:
                values = random_values(frame, random_miss(measure))
            elif measure == MISS_AUC:
                values = miss_auc(cell)
            elif measure == "random_miss_rate":
                values = 100.0 - cell["query_rate"]
            elif measure == "beats_random":
                values = random_advantage(cell)
            elif measure in cell:
                values = cell[measure]
            else:  # runs from before the budget columns
                values = pd.Series(dtype=float)
        finite_values = values.dropna()
        low, high = bootstrap_mean(finite_values, bootstrap_rng(quantity.name))
        ours = float(finite_values.mean()) if len(finite_values) else NAN
        rows.append(quantity.row(entry.name, ours, low, high))
    return rows


def fig6_sentence(rows: pd.DataFrame, entry: Artifact = BY_NAME["fig6_query_selection"]) -> str:
    """One sentence on Fig. 6: intervals that hold the paper's value, ranking, largest gap."""
    p = entry.prefix
    miss = rows[rows["quantity"].str.startswith(f"{p}_miss_rate_")].copy()
    miss["selector"] = miss["quantity"].str.removeprefix(f"{p}_miss_rate_")
    measured = miss[miss["ours"].map(is_finite_number)]
    if measured.empty:
        return "The sweep produced no results, so there is nothing to compare."
    reported = measured[measured["paper"].map(is_finite_number)]
    if reported.empty:
        return "No selector the paper has a bar of was measured, so there is nothing to compare."
    inside = sum(
        1
        for _, r in reported.iterrows()
        if is_finite_number(r["ci_low"]) and r["ci_low"] <= r["paper"] <= r["ci_high"]
    )
    ranking = " < ".join(measured.sort_values("ours")["selector"])
    gaps = (reported["ours"] - reported["paper"]).abs()
    worst = reported.loc[gaps.idxmax()]
    side = "lower" if worst["ours"] < worst["paper"] else "higher"
    gap = points(worst["ours"] - worst["paper"], "percent")
    query = rows[rows["quantity"] == f"{p}_query_rate_shiv"]["ours"]
    flags = (
        f"; SHIV flags {fmt(float(query.iloc[0]), 'percent')} of the roll-out states"
        if len(query) and is_finite_number(float(query.iloc[0]))
        else ""
    )
    against = []
    for _, r in rows[rows["quantity"].str.startswith(f"{p}_beats_random_")].iterrows():
        name = r["quantity"].removeprefix(f"{p}_beats_random_")
        if not is_finite_number(r["ours"]):
            continue
        interval = (
            f" [{r['ci_low']:+.1f}, {r['ci_high']:+.1f}]" if is_finite_number(r["ci_low"]) else ""
        )
        label = selector_label(name)
        against.append(
            f"{label} {r['ours']:+.1f}{interval}: "
            f"{verdict_against(r['ci_low'], r['ci_high'], label, 'random')}"
        )
    random_text = (
        " Against a random selector flagging as often (its expected miss rate minus the "
        "selector's, percentage points, 95 % interval over tracks): " + "; ".join(against) + "."
        if against
        else ""
    )
    paper_ranking = " < ".join(entry.paper_ranking())
    return (
        f"{inside} of {len(reported)} paper miss rates lie within our 95 % intervals; our miss "
        f"rates order the selectors {ranking} (paper: {paper_ranking}), and the "
        f"largest difference is {worst['selector']}, {gap} "
        f"{side} than the paper's{flags}.{random_text}"
    )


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


class QuerySelectionKind(ArtifactKind):
    """Fig. 6: selectors fitted on D0, scored on the D0 policy's first roll-out."""

    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        return make_query_selection(results_dir, out_dir, skip_unfinished, entry)

    def report_figure(self, entry: Artifact, out_dir: Path) -> str:
        """The paper's bars, then the miss rate against budget."""
        figures = [
            (self.figure(entry), entry.title),
            (f"{entry.name}{CURVES_SUFFIX}.png", f"{entry.title}, at equal budgets"),
        ]
        return "\n\n".join(
            f"![{title}]({name})" if (out_dir / name).is_file() else "(figure not produced)"
            for name, title in figures
        )

    def quantities(self, entry: Artifact) -> list[Quantity]:
        return [
            Quantity(
                f"{entry.prefix}_{measure}_{name}",
                unit,
                selector.paper_miss_rate if measure == "miss_rate" else NAN,
                measure,
                name,
            )
            for measure, unit in MEASURES.items()
            for name, selector in entry.selectors.items()
        ] + budget_quantities(entry)

    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        return fig6_rows(results, entry)

    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        text = fig6_sentence(rows, entry)
        if budgets := equal_budget_sentence(rows, entry):
            text += f"\n\n{budgets}"
        return text

    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        return {"n_seeds": int(frame["seed"].nunique())}

    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        return " | | |"


#: The kind's one instance.
QUERY_SELECTION = QuerySelectionKind()
