"""The report's table of quantities and the verdict of each row: ours against the paper's,
or, for a comparison with random, which side of zero its interval lies on (the family-wise
interval where the row belongs to a family of comparisons,
:mod:`shiv.experiments.report.families`), and the largest difference it leaves open."""

from __future__ import annotations

import pandas as pd

from shiv.experiments.artifacts.style import label
from shiv.experiments.measures import NO_INTERVAL
from shiv.experiments.numbers import NOT_MEASURED, against_paper, comparison_words, fmt
from shiv.params import is_finite_number

#: A verdict resting on a comparison's own interval where it should rest on its family's.
ALONE = "on its own interval alone (no family-wise interval)"


def compared(quantity: str) -> str | None:
    """Who a comparison row compares with random (None for a row that compares nothing)."""
    if "_budget_" in quantity and quantity.endswith("_minus_random"):
        # <domain>_budget_<b>_<selector>_minus_random: the selector against random at b.
        selector = quantity.split("_budget_", 1)[1].removesuffix("_minus_random").split("_", 1)[1]
        return label(selector)
    if quantity.endswith("_shiv_minus_random"):
        return "SHIV"
    if quantity.startswith("fig6_beats_random_"):
        return label(quantity.removeprefix("fig6_beats_random_"), "the selector")
    return None


def family_interval(row: pd.Series) -> tuple[float, float] | None:
    """A row's family-wise interval, or None where it has none."""
    low, high = row.get("family_ci_low"), row.get("family_ci_high")
    if is_finite_number(low) and is_finite_number(high):
        return float(low), float(high)
    return None


def verdict(row: pd.Series) -> str:
    """A ``summary.csv`` row's verdict: a selector against random (equal budgets, SHIV's own
    budget) by its family-wise interval, or by its own interval alone, labelled so, where it
    has none (Fig. 6's comparisons belong to no family); else our value against the paper's."""
    q = str(row["quantity"])
    if not is_finite_number(row["ours"]):
        return NOT_MEASURED
    name = compared(q)
    if name is None:
        return against_paper(row)
    unit = row["unit"]
    family = family_interval(row)
    if family is not None:
        return comparison_words(*family, name, unit=unit)
    alone = comparison_words(row["ci_low"], row["ci_high"], name, unit=unit)
    if q.startswith("fig6_") or alone == NO_INTERVAL:
        return alone
    return f"{alone} {ALONE}"


def quantity_table(rows: pd.DataFrame) -> str:
    """A Markdown table of quantities: paper, ours, the row's own interval, the family-wise
    interval (comparisons of a family), verdict."""
    lines = [
        "| quantity | paper | ours | 95 % interval (this row alone) | family-wise 95 % interval "
        "| comparison |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for _, row in rows.iterrows():
        q, unit = row["quantity"], row["unit"]
        interval = (
            f"[{fmt(row['ci_low'], unit)}, {fmt(row['ci_high'], unit)}]"
            if is_finite_number(row["ci_low"]) and is_finite_number(row["ours"])
            else "n/a"
        )
        family = family_interval(row)
        family_cell = (
            f"[{fmt(family[0], unit)}, {fmt(family[1], unit)}]"
            if family is not None and is_finite_number(row["ours"])
            else "n/a"
        )
        lines.append(
            f"| `{q}` | {fmt(row['paper'], unit)} | {fmt(row['ours'], unit)} | {interval} "
            f"| {family_cell} | {verdict(row)} |"
        )
    return "\n".join(lines)
