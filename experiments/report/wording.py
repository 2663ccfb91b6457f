"""The report's table of quantities and the verdict of each row: ours against the paper's,
or, for a comparison with random, which side of zero its interval lies on."""

from __future__ import annotations

import pandas as pd

from shiv.experiments.artifacts.style import label
from shiv.experiments.measures import verdict_against
from shiv.experiments.numbers import against_paper, fmt
from shiv.params import is_finite_number


def verdict(row: pd.Series) -> str:
    """A ``summary.csv`` row's verdict: a selector against random (equal budgets, SHIV's own
    budget, Fig. 6) by its interval, else our value against the paper's."""
    low, high = row["ci_low"], row["ci_high"]
    q = row["quantity"]
    if not is_finite_number(row["ours"]):
        return "not measured"
    if "_budget_" in q and q.endswith("_minus_random"):
        # <domain>_budget_<b>_<selector>_minus_random: the selector against random at b.
        selector = q.split("_budget_", 1)[1].removesuffix("_minus_random").split("_", 1)[1]
        return verdict_against(low, high, label(selector), "random")
    if q.endswith("_shiv_minus_random"):
        return verdict_against(low, high, "SHIV", "random")
    if q.startswith("fig6_beats_random_"):
        name = label(q.removeprefix("fig6_beats_random_"), "the selector")
        return verdict_against(low, high, name, "random")
    return against_paper(row)


def quantity_table(rows: pd.DataFrame) -> str:
    """A Markdown table of quantities: paper, ours, interval, verdict."""
    lines = ["| quantity | paper | ours | 95 % interval | comparison |", "|---|---:|---:|---:|---|"]
    for _, row in rows.iterrows():
        q, unit = row["quantity"], row["unit"]
        interval = (
            f"[{fmt(row['ci_low'], unit)}, {fmt(row['ci_high'], unit)}]"
            if is_finite_number(row["ci_low"]) and is_finite_number(row["ours"])
            else "n/a"
        )
        lines.append(
            f"| `{q}` | {fmt(row['paper'], unit)} | {fmt(row['ours'], unit)} | {interval} "
            f"| {verdict(row)} |"
        )
    return "\n".join(lines)
