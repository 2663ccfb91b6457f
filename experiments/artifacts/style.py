"""How each method and selector is named and drawn: one table for every figure and sentence.

:data:`LOOKS` gives each a label (sentences, tables and the legends of the equal-budget and
Fig. 6 figures), a colour and a marker (the equal-budget curves, which must keep nine
selectors apart, and the learning curves), and a line width where curves are drawn over each
other (the learning curves draw DAgger first and widest, so a curve lying on it stays
visible). Its order is the order in which figures, CSVs and the report list selectors.

Two rows are roles rather than selectors: ``random`` is the reference at a budget (dashed
black, no marker), ``random_control`` the random control matched to SHIV's queries in the
learning curves (Fig. 3-5). Fig. 6's bars and lines take their colours from a palette by
position, and its flag reasons from the selector classes.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Look:
    """A method's or selector's label, colour, marker and (learning curves) line width."""

    label: str
    colour: str
    marker: str
    width: float = 1.5
    #: The learning curves' legend, where it differs from the label.
    legend: str = ""


LOOKS: dict[str, Look] = {
    "random": Look("Random", "black", ""),
    "novelty": Look("One-class SVM", "#1f77b4", "o"),
    "shiv": Look("SHIV", "#e6750a", "s", width=1.6, legend="shiv"),
    "shiv_code_b": Look("SHIV (authors' code B)", "#8c4a00", "D"),
    "qbc": Look("Query by committee", "#2ca02c", "^"),
    "confidence": Look("Confidence", "#d62728", "v"),
    "mmd": Look("MMD", "#17becf", "<"),
    "ensemble": Look("Ensemble variance", "#9467bd", "P"),
    "safedagger": Look("SafeDAgger classifier", "#e377c2", "X"),
    "knn": Look("k-NN distance", "#7f7f7f", "*"),
    "dagger": Look("DAgger", "#1b9e9e", "o", width=3.0, legend="dagger"),
    "random_control": Look(
        "Random (as many queries as SHIV)",
        "#7a7a7a",
        "^",
        width=1.4,
        legend="random, as many queries as SHIV",
    ),
}
#: The selectors in the order figures, CSVs and the report list them (others follow by name).
ORDER: tuple[str, ...] = tuple(name for name in LOOKS if name not in ("dagger", "random_control"))


def label(name: str, default: str | None = None) -> str:
    """How ``name`` is written in sentences, tables and legends (``default``, else the name
    itself, for one the table does not know)."""
    look = LOOKS.get(name)
    if look is not None:
        return look.label
    return name if default is None else default


def ordered(names: object) -> list[str]:
    """``names`` (any iterable) without repeats, in :data:`ORDER`, unknown ones last by name."""
    rank = {s: i for i, s in enumerate(ORDER)}
    return sorted({str(s) for s in names}, key=lambda s: (rank.get(s, len(rank)), s))
