"""What the learning curves (Fig. 3-5) report besides the query reduction: the task's outcome
and the audit.

- The task: the final policies' outcome columns of ``results.csv`` besides their cost (an
  artifact's ``task_measures``, e.g. grasping's evaluation success rate and objects knocked
  off), per method, with the trials that need no labels.
- The audit: SHIV's base rate of truly risky roll-out states, and each of its flag reasons'
  enrichment over it (the precision of its flags over the base rate of the same roll-outs),
  each with a bootstrap interval over seeds.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from shiv.experiments.measures import (
    N_BOOT,
    bootstrap_mean,
    bootstrap_rng,
    measured_costs,
    pad_runs,
    runs_without_labels,
    seed_bootstrap,
)
from shiv.experiments.numbers import fmt
from shiv.experiments.registry import NAN, Artifact, Quantity, Unit
from shiv.params import is_finite_number
from shiv.selectors.shiv_selector import SHIV

#: A task measure's name in ``summary.csv`` and its unit.
TASK_QUANTITIES: dict[str, tuple[str, Unit]] = {
    "eval_success_rate": ("success_rate", "success rate"),
    "eval_knocked": ("knocked", "objects knocked off"),
}

#: The methods a task measure is reported for, in the figure's order.
TASK_METHODS = ("dagger", "shiv", "random")

#: SHIV's flag reasons, whose precision the audit records per iteration (``results.csv``'s
#: ``audit_precision_<reason>``).
AUDIT_REASONS: tuple[str, ...] = SHIV.flag_reasons


def task_quantities(entry: Artifact) -> list[Quantity]:
    """The trials that need no labels, then each task measure of each method."""
    d = entry.prefix
    task = [
        Quantity(
            f"{d}_final_{TASK_QUANTITIES[column][0]}_{method}",
            TASK_QUANTITIES[column][1],
            measure="task",
            of=f"{column}:{method}",
        )
        for column in entry.task_measures
        for method in TASK_METHODS
    ]
    no_labels = (
        [Quantity(f"{d}_trials_without_labels", "trials", measure="no_labels")]
        if entry.task_measures
        else []
    )
    return no_labels + task


def audit_quantities(entry: Artifact) -> list[Quantity]:
    """SHIV's base rate of truly risky states, then each flag reason's enrichment."""
    d = entry.prefix
    return [
        Quantity(f"{d}_audit_risky_rate", "fraction", measure="audit"),
        *(
            Quantity(f"{d}_audit_enrichment_{r}", "enrichment", measure="audit", of=r)
            for r in AUDIT_REASONS
        ),
    ]


def task_rows(entry: Artifact, results: pd.DataFrame | None) -> list[dict]:
    """The trials that need no labels, then each task measure of each method's final policy:
    the mean over seeds (runs that stopped early carried forward, as in the curves) with a
    bootstrap interval over seeds; NaN where the runs do not record it."""
    quantities = task_quantities(entry)
    rows = []
    padded = pad_runs(measured_costs(results)) if results is not None else None
    for quantity in quantities:
        ours, low, high = NAN, NAN, NAN
        if padded is not None and quantity.measure == "no_labels":
            ours = float(runs_without_labels(results).get("shiv", 0))
        elif padded is not None and quantity.of.split(":")[0] in padded:
            column, method = quantity.of.split(":")
            final = padded[
                (padded["method"] == method) & (padded["iteration"] == padded["iteration"].max())
            ][column].dropna()
            if len(final):
                ours = float(final.mean())
                low, high = bootstrap_mean(final, bootstrap_rng(quantity.name))
        rows.append(quantity.row(entry.name, ours, low, high))
    return rows


def audit_cells(results: pd.DataFrame, reason: str) -> pd.DataFrame:
    """SHIV's audited iterations where ``reason`` flagged a state: per seed, the sums of the
    precision of its flags and of the base rate over those iterations (columns
    ``precision``, ``risky``)."""
    column = f"audit_precision_{reason}"
    shiv = results[results["method"] == "shiv"]
    cells = shiv[shiv[column].notna() & shiv["audit_risky_rate"].notna()]
    grouped = cells.groupby("seed")
    return pd.DataFrame(
        {"precision": grouped[column].sum(), "risky": grouped["audit_risky_rate"].sum()}
    )


def audit_enrichment(
    results: pd.DataFrame, reason: str, rng: np.random.Generator, n_boot: int = N_BOOT
) -> tuple[float, float, float]:
    """(enrichment, ci_low, ci_high) of ``reason``'s flags: SHIV's mean precision of them over
    the mean base rate of the same roll-outs (the audited iterations where the reason flagged
    a state), with a bootstrap interval over seeds; NaN where it never flagged or nothing was
    risky."""
    cells = audit_cells(results, reason)
    precision, risky = cells["precision"].to_numpy(float), cells["risky"].to_numpy(float)

    def statistic(picked: np.ndarray) -> float:
        base = risky[picked].sum()
        return float(precision[picked].sum() / base) if base > 0 else NAN

    if not len(cells):
        return NAN, NAN, NAN
    (low,), (high,), _ = seed_bootstrap(statistic, len(cells), rng, n_boot)
    return statistic(np.arange(len(cells))), float(low), float(high)


def audit_rows(entry: Artifact, results: pd.DataFrame | None) -> list[dict]:
    """The audit's rows: SHIV's base rate of truly risky roll-out states (mean over seeds of
    each seed's mean over its audited iterations) and each flag reason's enrichment over it
    (:func:`audit_enrichment`); NaN where the runs have no audit (``audit=false``, a person
    labelling, or runs older than the audit)."""
    rate_q, *enrichment_q = audit_quantities(entry)
    audited = (
        results is not None and "audit_risky_rate" in results and "method" in results
    ) and results.loc[results["method"] == "shiv", "audit_risky_rate"].notna().any()
    if not audited:
        return [q.row(entry.name, NAN, NAN, NAN) for q in (rate_q, *enrichment_q)]
    shiv = results[results["method"] == "shiv"]
    per_seed = shiv.groupby("seed")["audit_risky_rate"].mean().dropna()
    rows = [
        rate_q.row(
            entry.name,
            float(per_seed.mean()),
            *bootstrap_mean(per_seed, bootstrap_rng(rate_q.name)),
        )
    ]
    for quantity in enrichment_q:
        if f"audit_precision_{quantity.of}" not in results:
            rows.append(quantity.row(entry.name, NAN, NAN, NAN))
            continue
        values = audit_enrichment(results, quantity.of, bootstrap_rng(quantity.name))
        rows.append(quantity.row(entry.name, *values))
    return rows


def task_sentence(entry: Artifact, rows: pd.DataFrame, results: pd.DataFrame | None) -> str:
    """The task's outcome beside its cost (final policies' evaluation episodes) and how the
    trials that need no labels are counted ('' for an artifact without task measures)."""
    if not entry.task_measures:
        return ""
    by_name = rows.set_index("quantity")
    n = int(results["seed"].nunique()) if results is not None and not results.empty else 0
    parts = []
    for method in TASK_METHODS:
        values = []
        for column in entry.task_measures:
            short, unit = TASK_QUANTITIES[column]
            q = f"{entry.prefix}_final_{short}_{method}"
            if q in by_name.index and is_finite_number(by_name.loc[q, "ours"]):
                r = by_name.loc[q]
                interval = (
                    f" [{fmt(r['ci_low'], unit)}, {fmt(r['ci_high'], unit)}]"
                    if is_finite_number(r["ci_low"])
                    else ""
                )
                values.append(f"{short.replace('_', ' ')} {fmt(r['ours'], unit)}{interval}")
        if values:
            parts.append(f"{method}: " + ", ".join(values))
    text = (
        "As a task (each method's final policy over its evaluation episodes, mean over "
        f"{n} trials, 95 % interval over trials): " + "; ".join(parts) + "."
        if parts
        else "The runs have no evaluation episodes, so the task's success rate and objects "
        "knocked off are not measured (only the learning roll-out's cost)."
    )
    q = f"{entry.prefix}_trials_without_labels"
    k = by_name.loc[q, "ours"] if q in by_name.index else NAN
    if is_finite_number(k) and not k:
        text += f" None of the {n} trials stops at iteration 0: every one needed labels."
    elif is_finite_number(k):
        text += (
            f" {int(k)} of {n} trials need no labels: the D0 policy already meets the stop "
            "rule, so the run stops at iteration 0. Such a trial is never left out of an "
            "average: every curve, the headline, the random comparison and the task measures "
            "count it at 0 labels and at its D0 policy's cost and outcome in every iteration, "
            "and the figure's legend and footer say how many there are."
        )
    return text
