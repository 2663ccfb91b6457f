"""The query-selection experiment of paper Sec. VI-B.1 (Fig. 6): which selectors it compares
and at which query budgets. Its run is :mod:`shiv.app.query_selection.experiment`.

This module is a leaf (it imports nothing of the application), so the run's config schema
(:mod:`shiv.app.config`) and the reproduction's figure read these settings without loading
the experiment.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: The selectors the query-selection experiment (paper Fig. 6) compares: the paper's five in
#: its order of bars, then the peers' gates (ensemble variance, SafeDAgger's safety classifier,
#: nearest-neighbour distance); the one list (the reproduction's registry reads it).
FIG6_SELECTORS: tuple[str, ...] = (
    "confidence",
    "mmd",
    "qbc",
    "novelty",
    "shiv",
    "ensemble",
    "safedagger",
    "knn",
)

#: The query budgets (percent of the roll-out's states) of the equal-budget comparison.
BUDGETS: tuple[int, ...] = (1, 2, 5, 8, 10, 15, 20, 30, 40, 50, 65, 80, 100)


def budget_column(budget: int) -> str:
    """The results column of the miss rate at query budget ``budget`` percent."""
    return f"miss_at_budget_{budget}"


@dataclass
class QuerySelectionConfig:
    """The selectors the query-selection experiment (paper Fig. 6) compares."""

    methods: list[str] = field(default_factory=lambda: list(FIG6_SELECTORS))
