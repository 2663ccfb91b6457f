"""How the reproduction writes a number: one rule for "is there a value", the formatting of
each ``summary.csv`` unit, and where our value stands against the paper's.

The vocabulary every layer shares: the artifact kinds' sentences
(:mod:`shiv.experiments.artifacts`), the report's tables and Findings
(:mod:`shiv.experiments.report.document`).
"""

from __future__ import annotations

import pandas as pd

from shiv.experiments.measures import (
    MIN_RELATIVE_SPAN,
    NO_INTERVAL,
    can_normalise,
    largest_open,
    normalisation_constants,
)
from shiv.experiments.registry import Unit
from shiv.params import is_finite_number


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


def against_paper(row: pd.Series) -> str:
    """Where a ``summary.csv`` row's value stands against the paper's: within our interval,
    or how far off (a row without a paper value says so)."""
    paper, ours, low, high = row["paper"], row["ours"], row["ci_low"], row["ci_high"]
    unit = row["unit"]
    if not is_finite_number(ours):
        return "not measured"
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


#: The unit of every comparison with random in normalised performance.
DIFFERENCE: Unit = "normalised performance difference"
#: What a comparison without an estimate says.
NOT_MEASURED = "not measured"


def no_difference(low: float, high: float, unit: Unit = DIFFERENCE) -> str:
    """What an interval of a difference that includes zero rules out, in words: "no
    difference larger than +0.120 either way" (:func:`~shiv.experiments.measures.largest_open`)."""
    return f"no difference larger than {fmt(largest_open(low, high), unit)} either way"


def comparison_words(
    low: float, high: float, better: str, worse: str = "random", unit: Unit = DIFFERENCE
) -> str:
    """The verdict of an interval of (``better`` - ``worse``): "X beats random", "random beats
    X", or, where it includes zero, the largest difference it leaves open
    (:func:`no_difference`); :data:`~shiv.experiments.measures.NO_INTERVAL` without one."""
    if not (is_finite_number(low) and is_finite_number(high)):
        return NO_INTERVAL
    if low > 0:
        return f"{better} beats {worse}"
    if high < 0:
        return f"{worse} beats {better}"
    return no_difference(low, high, unit)
