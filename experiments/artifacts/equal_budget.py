"""Equal-budget learning curves: every selector asks the same share of each roll-out, against
random asking as many.

SHIV (Laskey et al., ICRA 2016, Sec. VI) is compared with DAgger, which asks about every state;
its gain may come from asking fewer states rather than from asking the right ones. Here every
selector runs with ``method.budget=b``: at every online iteration it asks the round(b x T)
highest-scoring of the roll-out's T states, and ``method=random method.budget=b`` asks a random
share b, so at each budget every curve sits at the same labels and the selection is the only
difference. ``make_equal_budget`` turns one domain's sweep (``conf/sweep/budget_<domain>.yaml``:
selectors x budgets x seeds) into

- ``<artifact>.csv``: per selector, budget and iteration, the mean normalised performance over
  seeds with its 95 % interval, the seeds behind it and the mean states labelled;
- ``<artifact>_points.csv``: per selector and budget, the final policy's normalised
  performance and its mean over the online iterations (1..K), each with its interval;
- ``<artifact>_vs_random.csv``: per selector (random aside) and budget, the selector's
  normalised performance minus random's at the same budget, paired by seed and averaged over
  the online iterations (:func:`~shiv.experiments.measures.random_control_difference`), with
  a seed-bootstrap interval that recomputes C_base and C_sup on every resample (this
  comparison's alone) and ``largest_open``, the largest difference that interval leaves
  open either way;
- ``<artifact>_per_seed.csv``: per selector, budget and seed, the paired difference those
  rows are computed from (:func:`~shiv.experiments.measures.paired_differences`: ``difference``
  and the seed's ``cost_gap``, ``base_cost`` and ``supervisor_cost``), from which the report
  computes the family-wise intervals of every selector x budget at once
  (:mod:`shiv.experiments.report.families`) without the runs;
- ``<artifact>.png``, drawn from ``<artifact>_points.csv`` alone.

Normalised performance is (C_base - C) / (C_base - C_sup) on each policy's evaluation cost
(:func:`~shiv.experiments.measures.measured_costs`), C_base the mean over seeds of iteration
0's cost (the D0 policy, the same for every selector and budget of a seed), C_sup the
supervisor's; where C_base - C_sup is too small to normalise by, every value is NaN. Runs that
stopped early (the stop rule) keep their last policy for the later iterations. The curves'
and points' intervals are bootstrap intervals of the mean over seeds with C_base and C_sup
fixed; the differences against random are the ones ``summary.csv`` reports.

:class:`EqualBudgetKind` is the kind's strategy: those files, the ``summary.csv`` rows
``<domain>_budget_<b>_<selector>_minus_random`` (b in percent), and the REPORT sentences; no
ablation uses it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.experiments.artifacts.kind import ArtifactKind
from shiv.experiments.artifacts.learning_curve import scale_note
from shiv.experiments.artifacts.style import LOOKS, label, ordered
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    NO_INTERVAL,
    PAIRED_COLUMNS,
    bootstrap_mean,
    bootstrap_rng,
    can_normalise,
    largest_open,
    measured_costs,
    pad_runs,
    paired_differences,
    random_control_difference,
)
from shiv.experiments.numbers import DIFFERENCE, comparison_words, fmt, undefined_performance
from shiv.experiments.registry import NAN, Artifact, Quantity, Unit, swept_values
from shiv.params import is_finite_number

#: The reference every selector is compared with at each budget.
REFERENCE = "random"
RUN_KEYS = ["method", "budget", "seed"]
UNIT: Unit = "normalised performance difference"
#: The figure's two panels: the measure of ``<artifact>_points.csv`` and its axis label.
PANELS = {
    "final": "the final policy",
    "online_mean": "mean over the online iterations",
}


def budget_label(budget: float) -> str:
    """A budget as a percentage without trailing zeros (0.05 -> ``5``), as quantities name it."""
    return f"{round(100 * float(budget), 6):g}"


def with_budget_performance(results: pd.DataFrame) -> pd.DataFrame:
    """The budget sweep's runs, padded per (selector, budget, seed), with ``performance``.

    Rows without a ``budget`` (not runs of an equal-budget sweep) are left out. C_base is the
    mean over seeds of each seed's iteration-0 cost, C_sup the mean over seeds of the
    supervisor's; ``performance`` is NaN throughout where they cannot normalise.
    """
    data = measured_costs(results)
    if "budget" not in data:
        raise ValueError(
            "the runs have no 'budget' column: an equal-budget artifact needs runs made with "
            "method.budget=b (conf/sweep/budget_<domain>.yaml)"
        )
    data = data[data["budget"].notna()].copy()
    data["budget"] = data["budget"].astype(float).round(6)
    data["method"] = data["method"].astype(str)
    data = pad_runs(data, RUN_KEYS)
    base = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
    sup = data.groupby("seed")["supervisor_cost"].first()
    c_base, c_sup = float(base.mean()), float(sup.mean())
    normalisable = can_normalise(c_base, c_sup)
    data["performance"] = (c_base - data["cost"]) / (c_base - c_sup) if normalisable else np.nan
    return data


def _interval(values: pd.Series, quantity: str, n_boot: int) -> tuple[float, float, float]:
    """(mean, ci_low, ci_high) of ``values`` over seeds; NaN where nothing is finite."""
    finite = values[np.isfinite(values.to_numpy(float))]
    if finite.empty:
        return NAN, NAN, NAN
    low, high = bootstrap_mean(finite, bootstrap_rng(quantity), n_boot)
    return float(finite.mean()), low, high


def budget_curves(data: pd.DataFrame, artifact: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Per selector, budget and iteration: mean normalised performance over seeds, its 95 %
    interval, the seeds and the mean states labelled (``data``: :func:`with_budget_performance`)."""
    rows = []
    for (selector, budget, iteration), cell in data.groupby(["method", "budget", "iteration"]):
        name = f"{artifact}:{selector}:{budget_label(budget)}:{int(iteration)}"
        mean, low, high = _interval(cell["performance"], name, n_boot)
        rows.append(
            {
                "selector": selector,
                "budget": float(budget),
                "iteration": int(iteration),
                "mean": mean,
                "ci_low": low,
                "ci_high": high,
                "n_seeds": int(cell["seed"].nunique()),
                "labels_mean": float(cell["states_labeled"].mean()),
            }
        )
    return _sorted(pd.DataFrame(rows, columns=CURVE_COLUMNS), ["budget", "iteration"])


CURVE_COLUMNS = [
    "selector",
    "budget",
    "iteration",
    "mean",
    "ci_low",
    "ci_high",
    "n_seeds",
    "labels_mean",
]
POINT_COLUMNS = ["selector", "budget", "measure", "mean", "ci_low", "ci_high", "n_seeds"]
POINT_COLUMNS += ["labels_mean", "cost_mean"]


def _sorted(frame: pd.DataFrame, then: list[str]) -> pd.DataFrame:
    """``frame`` by selector (:data:`shiv.experiments.artifacts.style.ORDER`), then by ``then``."""
    if frame.empty:
        return frame
    rank = {s: i for i, s in enumerate(ordered(frame["selector"].unique()))}
    key = frame["selector"].map(rank)
    return (
        frame.assign(_rank=key)
        .sort_values(["_rank", *then])
        .drop(columns="_rank")
        .reset_index(drop=True)
    )


def budget_points(data: pd.DataFrame, artifact: str, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Per selector and budget: the final policy's normalised performance (``final``) and
    each seed's mean over the online iterations 1..K (``online_mean``), mean over seeds with
    a 95 % interval, the final states labelled, and the same mean of the raw cost (what the
    figure draws where normalised performance is undefined)."""
    last = int(data["iteration"].max())
    rows = []
    for (selector, budget), cell in data.groupby(["method", "budget"]):
        rows_of = {
            "final": cell[cell["iteration"] == last],
            "online_mean": cell[cell["iteration"] >= 1],
        }
        labels = float(cell[cell["iteration"] == last]["states_labeled"].mean())
        for measure, rows_in in rows_of.items():
            values = rows_in.groupby("seed")["performance"].mean()
            cost = float(rows_in.groupby("seed")["cost"].mean().mean())
            name = f"{artifact}:{selector}:{budget_label(budget)}:{measure}"
            mean, low, high = _interval(values, name, n_boot)
            rows.append(
                {
                    "selector": selector,
                    "budget": float(budget),
                    "measure": measure,
                    "mean": mean,
                    "ci_low": low,
                    "ci_high": high,
                    "n_seeds": int(cell["seed"].nunique()),
                    "labels_mean": labels,
                    "cost_mean": cost,
                }
            )
    return _sorted(pd.DataFrame(rows, columns=POINT_COLUMNS), ["measure", "budget"])


def quantity_name(domain: str, budget: float, selector: str) -> str:
    """``summary.csv``'s name of a selector against random at a budget (b in percent)."""
    return f"{domain}_budget_{budget_label(budget)}_{selector}_minus_random"


VS_RANDOM_COLUMNS = [
    "selector",
    "budget",
    "difference",
    "ci_low",
    "ci_high",
    "boot_defined",
    "labels_selector",
    "labels_random",
    "n_seeds",
    "largest_open",
]
#: ``<artifact>_per_seed.csv``: one row per selector, budget and seed.
PER_SEED_COLUMNS = ["selector", "budget", *PAIRED_COLUMNS]


def against_random(
    data: pd.DataFrame,
    domain: str,
    selectors: list[str] | None = None,
    budgets: list[float] | None = None,
    n_boot: int = N_BOOT,
) -> pd.DataFrame:
    """Per selector (random aside) and budget: its normalised performance minus random's at
    the same budget, paired by seed, averaged over the online iterations, with a
    seed-bootstrap interval from the generator of its ``summary.csv`` name.

    ``selectors`` and ``budgets`` default to those in ``data``; a pair without runs, or
    whose budget has no random runs, gets NaN (and ``n_seeds`` 0), as does every pair where
    C_base - C_sup is too small to normalise by.
    """
    selectors = ordered(data["method"].unique()) if selectors is None else list(selectors)
    budgets = sorted(data["budget"].unique()) if budgets is None else list(budgets)
    rows = []
    for selector in (s for s in selectors if s != REFERENCE):
        for budget in budgets:
            at = data[np.isclose(data["budget"], float(budget))]
            pair = at[at["method"].isin([selector, REFERENCE])]
            result = random_control_difference(
                pair,
                treatment=selector,
                control=REFERENCE,
                n_boot=n_boot,
                rng=bootstrap_rng(quantity_name(domain, budget, selector)),
            )
            rows.append(
                {
                    "selector": selector,
                    "budget": float(budget),
                    "difference": result["difference"],
                    "ci_low": result["ci_low"],
                    "ci_high": result["ci_high"],
                    "boot_defined": result["boot_defined"],
                    "labels_selector": result[f"labels_{selector}"],
                    "labels_random": result[f"labels_{REFERENCE}"],
                    "n_seeds": result["n_seeds"],
                    "largest_open": largest_open(result["ci_low"], result["ci_high"]),
                }
            )
    return pd.DataFrame(rows, columns=VS_RANDOM_COLUMNS)


def per_seed_against_random(
    data: pd.DataFrame, selectors: list[str] | None = None, budgets: list[float] | None = None
) -> pd.DataFrame:
    """Per selector (random aside), budget and seed: the paired difference
    :func:`against_random`'s rows are computed from
    (:func:`~shiv.experiments.measures.paired_differences`; :data:`PER_SEED_COLUMNS`). A pair
    without runs has no rows."""
    selectors = ordered(data["method"].unique()) if selectors is None else list(selectors)
    budgets = sorted(data["budget"].unique()) if budgets is None else list(budgets)
    parts = []
    for selector in (s for s in selectors if s != REFERENCE):
        for budget in budgets:
            at = data[np.isclose(data["budget"], float(budget))]
            pair = at[at["method"].isin([selector, REFERENCE])]
            if pair.empty:
                continue
            table = paired_differences(pair, treatment=selector, control=REFERENCE)
            if len(table):
                parts.append(table.assign(selector=selector, budget=float(budget)))
    if not parts:
        return pd.DataFrame(columns=PER_SEED_COLUMNS)
    return pd.concat(parts, ignore_index=True)[PER_SEED_COLUMNS]


# --- the figure ---------------------------------------------------------------------------


#: Horizontal spacing of the selectors' points around each budget (percentage points).
DODGE = 0.45


#: What the budget axis counts: a share of each roll-out (drawn in percent), or a number of
#: labels per iteration (``shiv.compare(..., budget_labels=n)``, drawn as it is).
BUDGET_AXES = {
    "share": "budget: % of each roll-out's states asked",
    "labels": "budget: states asked per iteration",
}


def plot_equal_budget(points_csv: Path, png_path: Path, title: str, scale: str) -> Path:
    """:func:`equal_budget_figure` of the points CSV, saved as ``png_path``; below paper
    scale its footer says the figure is a smoke test."""
    figure = equal_budget_figure(pd.read_csv(points_csv), title, note=scale_note(scale))
    return save_figure_atomic(figure, png_path)


def equal_budget_figure(
    points: pd.DataFrame, title: str, note: str = "", budget_axis: str = "share"
) -> Figure:
    """Two panels against the budget (``budget_axis``: :data:`BUDGET_AXES`): the final
    policy's normalised performance and its mean over the online iterations, one line per
    selector with its 95 % interval as error bars, random dashed black with a grey band as
    the reference. Drawn from the points (:func:`budget_points`, or its CSV); where
    normalised performance is undefined, the raw mean cost without bands, and the title says
    why. ``note``: a last line for the footer."""
    if budget_axis not in BUDGET_AXES:
        raise ValueError(f"budget_axis={budget_axis!r}: one of {tuple(BUDGET_AXES)}")
    fig = Figure(figsize=(11, 4.6))
    axes = fig.subplots(1, 2, sharey=True)
    defined = points["mean"].notna().any() if not points.empty else False
    budgets = sorted(points["budget"].unique()) if not points.empty else []
    # Percent for a share; a number of labels is drawn as it is, its selectors dodged by the
    # same share of the budgets' spacing as 0.45 points are of 5, 15 and 40 % (10 apart).
    scale_x = 100.0 if budget_axis == "share" else 1.0
    gaps = np.diff(budgets) if len(budgets) > 1 else np.array(budgets or [1.0], dtype=float)
    dodge = DODGE if budget_axis == "share" else DODGE / 10 * float(np.min(gaps))
    for ax, (measure, panel_title) in zip(axes, PANELS.items(), strict=True):
        panel = points[points["measure"] == measure]
        names = ordered(panel["selector"].unique()) if not panel.empty else []
        others = [s for s in names if s != REFERENCE]
        for selector in names:
            line = panel[panel["selector"] == selector].sort_values("budget")
            reference = selector == REFERENCE
            # Selectors side by side around each budget, so nine error bars stay apart.
            shift = 0.0 if reference else dodge * (others.index(selector) - (len(others) - 1) / 2)
            x = scale_x * line["budget"] + shift
            look = LOOKS.get(selector)
            colour = look.colour if look else "0.5"
            y = line["mean"] if defined else line["cost_mean"]
            ax.plot(
                x,
                y,
                ls="--" if reference else "-",
                lw=2.4 if reference else 1.2,
                marker=look.marker if look else "o",
                ms=5,
                color=colour,
                label=label(selector),
                zorder=3 if reference else 2,
            )
            if not defined:
                continue
            if reference:
                ax.fill_between(x, line["ci_low"], line["ci_high"], color="0.6", alpha=0.25, lw=0)
            else:
                below = (y - line["ci_low"]).clip(lower=0)
                above = (line["ci_high"] - y).clip(lower=0)
                ax.errorbar(
                    x, y, yerr=[below, above], fmt="none", ecolor=colour, elinewidth=0.9, capsize=2
                )
        ax.set_xticks([scale_x * b for b in budgets])
        ax.set_xlabel(BUDGET_AXES[budget_axis])
        ax.set_title(panel_title, fontsize=10)
        if defined:
            ax.axhline(1.0, color="0.4", ls=":", lw=1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(
        "normalised performance" if defined else "mean evaluation cost (raw; lower is better)"
    )
    axes[1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8, frameon=False)
    heading = title
    if not defined:
        heading += (
            "\nraw cost: normalised performance is undefined (C_base - C_sup is too small to "
            "normalise by)"
        )
    fig.suptitle(heading, y=1.04 if not defined else 1.0)
    n = int(points["n_seeds"].max()) if not points.empty else 0
    footer = (
        f"lines: mean over {n} seeds; bars (random: grey band): 95 % bootstrap interval over "
        "seeds; dotted: the supervisor (1)\nrandom (dashed black) asks as many states, chosen "
        "at random; selectors are drawn side by side around each budget"
        if defined
        else f"lines: mean over {n} seeds; random (dashed black) asks as many states, chosen "
        "at random"
    )
    if note:
        footer += f"\n{note}"
    fig.text(0.01, -0.02, footer, fontsize=7, va="top", ha="left", color="0.3")
    fig.subplots_adjust(right=0.8, wspace=0.08)
    return fig


def make_equal_budget(
    results_root: str | Path,
    out_dir: str | Path,
    artifact: str,
    domain: str,
    title: str,
    n_boot: int = N_BOOT,
    skip_unfinished: bool = False,
) -> pd.DataFrame:
    """Aggregate an equal-budget sweep into the artifact's CSVs and figure; returns the
    differences against random (``<artifact>_vs_random.csv``)."""
    out = Path(out_dir)
    results = load_results(results_root, skip_unfinished)
    data = with_budget_performance(results)
    scale = ",".join(sorted(results["scale"].astype(str).unique())) if "scale" in results else ""
    write_csv_atomic(budget_curves(data, artifact, n_boot), out / f"{artifact}.csv")
    points_csv = write_csv_atomic(
        budget_points(data, artifact, n_boot), out / f"{artifact}_points.csv"
    )
    versus = against_random(data, domain, n_boot=n_boot)
    write_csv_atomic(versus, out / f"{artifact}_vs_random.csv")
    write_csv_atomic(per_seed_against_random(data), out / f"{artifact}_per_seed.csv")
    plot_equal_budget(points_csv, out / f"{artifact}.png", title, scale or "paper")
    return versus


# --- REPORT sentences ---------------------------------------------------------------------


def _names(rows: pd.DataFrame) -> str:
    return ", ".join(label(str(s)) for s in rows["selector"])


def with_family(versus: pd.DataFrame, rows: pd.DataFrame | None, domain: str) -> pd.DataFrame:
    """``versus`` (``<artifact>_vs_random.csv``) with each row's family-wise interval
    (``family_ci_low``, ``family_ci_high``) from the artifact's ``summary.csv`` rows ``rows``
    (NaN where they have none)."""
    out = versus.copy()
    out["family_ci_low"] = out["family_ci_high"] = float("nan")
    if rows is None or "family_ci_low" not in rows:
        return out
    by_name = rows.set_index("quantity")
    for i, r in out.iterrows():
        name = quantity_name(domain, float(r["budget"]), str(r["selector"]))
        if name in by_name.index:
            out.loc[i, "family_ci_low"] = by_name.loc[name, "family_ci_low"]
            out.loc[i, "family_ci_high"] = by_name.loc[name, "family_ci_high"]
    return out


def budget_sentence(versus: pd.DataFrame, budget: float) -> str:
    """At one budget: the best selector against random with its intervals (this comparison's
    alone and the family-wise one, when ``versus`` has ``family_ci_*`` columns), and which
    beat random or lose to it family-wise, beside those whose own interval alone would say so."""
    rows = versus[np.isclose(versus["budget"], budget)]
    measured = rows[rows["difference"].map(is_finite_number)]
    head = f"At {budget_label(budget)} % of each roll-out"
    if measured.empty:
        return f"{head}, no selector is compared with random (no paired runs to normalise)."
    family = "family_ci_low" in measured and measured["family_ci_low"].map(is_finite_number).any()
    best = measured.loc[measured["difference"].idxmax()]
    name = label(str(best["selector"]))
    alone = (
        f"[{fmt(best['ci_low'], UNIT)}, {fmt(best['ci_high'], UNIT)}]"
        if is_finite_number(best["ci_low"])
        else "no interval"
    )
    if family and is_finite_number(best["family_ci_low"]):
        low, high = best["family_ci_low"], best["family_ci_high"]
        intervals = (
            f"this comparison alone {alone}; family-wise [{fmt(low, UNIT)}, {fmt(high, UNIT)}]"
        )
        verdict = comparison_words(low, high, name, unit=DIFFERENCE)
    else:
        intervals = f"this comparison alone {alone}; no family-wise interval"
        verdict = comparison_words(best["ci_low"], best["ci_high"], name, unit=DIFFERENCE)
        if verdict != NO_INTERVAL:
            verdict += " on its own interval alone"
    text = (
        f"{head}, the best against random is {name}, {fmt(best['difference'], UNIT)} "
        f"({int(best['n_seeds'])} seeds; {intervals}): {verdict}."
    )
    above_alone = measured[measured["ci_low"] > 0]
    below_alone = measured[measured["ci_high"] < 0]
    if not family:
        if len(above_alone):
            text += f" Beating random on its own interval alone: {_names(above_alone)}."
        else:
            text += " No selector beats random at this budget, even on its own interval alone."
        if len(below_alone):
            text += f" Random beats, on its own interval alone: {_names(below_alone)}."
        return text + " Without a family-wise interval no claim is made."
    above = measured[measured["family_ci_low"] > 0]
    below = measured[measured["family_ci_high"] < 0]
    if len(above):
        text += f" Family-wise, beating random: {_names(above)}."
    else:
        text += " Family-wise, no selector beats random at this budget."
    if len(below):
        text += f" Family-wise, random beats {_names(below)}."
    only = pd.concat(
        [
            above_alone[~above_alone.index.isin(above.index)],
            below_alone[~below_alone.index.isin(below.index)],
        ]
    )
    if len(only):
        text += (
            f" On its own interval alone (not a claim: its family-wise interval includes zero), "
            f"{_names(only)} would differ from random."
        )
    return text


def report_sentences(
    out_dir: Path, entry: Artifact, results: pd.DataFrame | None, rows: pd.DataFrame | None = None
) -> str:
    """The REPORT section's sentences: how the comparison is measured, then one per budget;
    ``rows`` (the artifact's ``summary.csv`` rows) give the family-wise intervals."""
    path = out_dir / f"{entry.name}_vs_random.csv"
    if not path.is_file():
        return "The sweep produced no results, so there is nothing to compare."
    versus = with_family(pd.read_csv(path), rows, entry.prefix)
    intro = (
        "Every selector asks the same share of each roll-out, its highest-scoring states, and "
        "random asks as many states chosen at random; the measure is the selector's normalised "
        "performance minus random's at the same budget, paired by seed and averaged over the "
        "online iterations, with two 95 % intervals over seeds: this comparison's alone, and "
        "the family-wise one, simultaneous over every selector x budget of the domain "
        "(the report's opening says how). A selector beats random, or random beats it, only "
        "where its family-wise interval excludes zero."
    )
    if not versus["difference"].map(is_finite_number).any():
        why = undefined_performance(results) if results is not None else None
        if why is not None:
            return f"{intro} No difference is measurable because {why}."
    sentences = [budget_sentence(versus, b) for b in sorted(versus["budget"].unique())]
    return "\n\n".join([intro, *sentences])


# --- the kind -----------------------------------------------------------------------------


class EqualBudgetKind(ArtifactKind):
    """Every selector and random at the same budgets, on one domain."""

    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        return make_equal_budget(
            results_dir,
            out_dir,
            artifact=entry.name,
            domain=entry.prefix,
            title=entry.figure_title or entry.title,
            skip_unfinished=skip_unfinished,
        )

    def selectors_and_budgets(self, entry: Artifact) -> tuple[list[str], list[float]]:
        """The selectors (random aside) and budgets the artifact's sweep runs, from its YAML."""
        selectors = ordered(swept_values(entry.name, "method"))
        budgets = sorted(float(b) for b in swept_values(entry.name, "method.budget"))
        return [s for s in selectors if s != REFERENCE], budgets

    def quantities(self, entry: Artifact) -> list[Quantity]:
        selectors, budgets = self.selectors_and_budgets(entry)
        return [
            Quantity(
                quantity_name(entry.prefix, b, s),
                UNIT,
                measure="minus_random",
                of=f"{s}:{budget_label(b)}",
            )
            for b in budgets
            for s in selectors
        ]

    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        path = artifact_dir / f"{entry.name}_vs_random.csv" if artifact_dir is not None else None
        versus = pd.read_csv(path) if path is not None and path.is_file() else None
        rows = []
        for quantity in self.quantities(entry):
            value = (NAN, NAN, NAN)
            if versus is not None:
                selector, budget = quantity.of.split(":")
                hit = versus[
                    (versus["selector"] == selector)
                    & np.isclose(versus["budget"], float(budget) / 100)
                ]
                if len(hit):
                    r = hit.iloc[0]
                    value = (float(r["difference"]), float(r["ci_low"]), float(r["ci_high"]))
            rows.append(quantity.row(entry.name, *value))
        return rows

    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        return report_sentences(out_dir, entry, results, rows)

    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        """No ablation varies an equal-budget artifact: no numbers."""
        return {}

    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        """No ablation varies an equal-budget artifact: no cells."""
        return ""


#: The kind's one instance.
EQUAL_BUDGET = EqualBudgetKind()

__all__ = [
    "EQUAL_BUDGET",
    "EqualBudgetKind",
    "against_random",
    "budget_curves",
    "budget_points",
    "equal_budget_figure",
    "make_equal_budget",
    "per_seed_against_random",
    "plot_equal_budget",
    "quantity_name",
    "with_budget_performance",
]
