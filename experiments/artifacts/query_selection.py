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
from matplotlib.figure import Figure

from shiv.app.config import METHOD_SCHEMAS
from shiv.app.query_selection import BUDGETS, budget_column
from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.experiments.artifacts.kind import ArtifactKind
from shiv.experiments.artifacts.query_selection_budgets import (
    CURVES_SUFFIX,
    MISS_AUC,
    RANDOM,
    SELECTORS,
    budget_curves,
    budget_quantities,
    equal_budget_sentence,
    miss_auc,
    plot_budget_curves,
    random_values,
)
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


def random_miss(measure: str) -> float:
    """The random control's expected miss rate (%) for ``measure``: 100 - q at budget q, and
    its mean over the budgets for :data:`MISS_AUC`."""
    if measure == MISS_AUC:
        return float(np.mean([100.0 - q for q in BUDGETS]))
    return 100.0 - {budget_column(q): q for q in BUDGETS}[measure]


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
