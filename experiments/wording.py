"""How the report writes numbers: one rule for "is there a value", the formatting of each
``summary.csv`` unit, and the verdict of our value against the paper's.

Shared by every artifact kind's report sentences (:mod:`shiv.experiments.kinds`) and by the
report itself (:mod:`shiv.experiments.report`).
"""

from __future__ import annotations

import pandas as pd

from shiv.experiments.measures import (
    MIN_RELATIVE_SPAN,
    NO_INTERVAL,
    can_normalise,
    normalisation_constants,
    verdict_against,
)
from shiv.experiments.registry import ARTIFACTS, Unit
from shiv.params import is_finite_number

#: How each Fig. 6 selector is named in sentences (the registry's bar labels), and random.
SELECTOR_LABELS: dict[str, str] = {
    name: selector.label for entry in ARTIFACTS for name, selector in entry.selectors.items()
} | {"random": "Random", "shiv_code_b": "SHIV (authors' code B)"}


def fmt(value: float, unit: Unit) -> str:
    """A value as the report prints it in its ``unit`` (``summary.csv``'s column): fractions
    and rates in %, signed differences with their sign, labels whole."""
    if not is_finite_number(value):
        return "n/a"
    if unit == "normalised performance difference":
        return f"{value:+.3f}"
    if unit == "percentage points":
        return f"{value:+.1f} points"
    if unit in ("fraction", "success rate"):
        return f"{100 * value:.1f} %"
    if unit == "objects knocked off":
        return f"{value:.2f}"
    if unit == "trials":
        return f"{value:.0f}"
    if unit == "percent":
        return f"{value:.1f} %"
    if unit == "states labelled":
        return f"{value:.0f}"
    if unit == "enrichment":
        return f"{value:.1f}x"
    if unit == "bandwidth":
        return f"{value:g}"
    return f"{value:.2f}"


def points(diff: float, unit: Unit) -> str:
    """The size of a difference in ``unit``: percentage points for fractions and rates."""
    if unit in ("fraction", "success rate"):
        return f"{100 * abs(diff):.1f} points"
    if unit in ("percent", "percentage points"):
        return f"{abs(diff):.1f} points"
    if unit == "states labelled":
        return f"{abs(diff):.0f} labels"
    if unit == "bandwidth":
        return f"{abs(diff):g}"
    return f"{abs(diff):.2f}"


def pct(x: object) -> str:
    """A fraction in %, or ``n/a``."""
    return "n/a" if not is_finite_number(x) else f"{100 * float(x):.1f} %"  # type: ignore[arg-type]


def num(x: object, digits: int = 2) -> str:
    """A number with ``digits`` decimals, or ``n/a``."""
    return "n/a" if not is_finite_number(x) else f"{float(x):.{digits}f}"  # type: ignore[arg-type]


def verdict(row: pd.Series) -> str:
    """Where our value stands against the paper's: within our interval, or how far off."""
    paper, ours, low, high = row["paper"], row["ours"], row["ci_low"], row["ci_high"]
    q, unit = row["quantity"], row["unit"]
    if not is_finite_number(ours):
        return "not measured"
    if "_budget_" in q and q.endswith("_minus_random"):
        # <domain>_budget_<b>_<selector>_minus_random: the selector against random at b.
        selector = q.split("_budget_", 1)[1].removesuffix("_minus_random").split("_", 1)[1]
        return verdict_against(low, high, SELECTOR_LABELS.get(selector, selector), "random")
    if q.endswith("_shiv_minus_random"):
        return verdict_against(low, high, "SHIV", "random")
    if q.startswith("fig6_beats_random_"):
        name = SELECTOR_LABELS.get(q.removeprefix("fig6_beats_random_"), "the selector")
        return verdict_against(low, high, name, "random")
    if not is_finite_number(paper):
        return "no paper value"
    scale = str(row.get("scale", "paper"))
    if scale != "paper":
        return f"not comparable at {scale} scale"
    if unit == "bandwidth":  # a choice from a grid, not an estimate: no interval to hold it
        return "the paper's value" if ours == paper else f"{ours / paper:.3g} × the paper's"
    if not (is_finite_number(low) and is_finite_number(high)):
        side = "lower" if ours < paper else "higher"
        return f"{points(ours - paper, unit)} {side} ({NO_INTERVAL})"
    if low <= paper <= high:
        return "paper within our 95 % interval"
    side = "lower" if ours < paper else "higher"
    return f"{points(ours - paper, unit)} {side}, paper outside our 95 % interval"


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


def undefined_performance(results: pd.DataFrame | None) -> str | None:
    """Why normalised performance is undefined for these runs, or None if it is defined."""
    if results is None or results.empty or "supervisor_cost" not in results:
        return None
    c_base, c_sup = normalisation_constants(results)
    if can_normalise(c_base, c_sup):
        return None
    return (
        f"normalised performance is undefined here: the D0 policy's mean cost ({c_base:.2f}) "
        f"is not above the supervisor's ({c_sup:.2f}) by more than "
        f"{100 * MIN_RELATIVE_SPAN:.0f} % of it, too small a gap to normalise by"
    )
