"""Normalised performance, (C_base - C) / (C_base - C_sup), and when it is defined.

C_base is the mean cost of the policy trained on D0 alone, C_sup the supervisor's mean cost
on the same seeds (SPEC's measures; the paper's figures normalise the same way). 1 means the
policy matches its supervisor, 0 the D0 policy. The one rule of the project: a run's closing
line, the reproduction's figures, CSVs, headline, random comparison and every bootstrap
resample of them (:mod:`shiv.experiments.measures`) normalise only where
:func:`can_normalise` says so.
"""

from __future__ import annotations

import math

#: C_base - C_sup at or below this share of C_base is too small to normalise by: the
#: normalised curve would be noise divided by almost nothing (quick needle: 1.370 vs 1.356).
MIN_RELATIVE_SPAN = 0.05


def can_normalise(c_base: float, c_sup: float) -> bool:
    """Whether (C_base - C) / (C_base - C_sup) is meaningful: the D0 policy must be clearly
    worse than the supervisor (by more than :data:`MIN_RELATIVE_SPAN` of C_base)."""
    span = c_base - c_sup
    return bool(math.isfinite(span) and span > MIN_RELATIVE_SPAN * max(abs(c_base), 1e-12))


def normalised_performance(cost: float, c_base: float, c_sup: float) -> float:
    """(C_base - cost) / (C_base - C_sup); NaN where :func:`can_normalise` refuses."""
    if not can_normalise(c_base, c_sup):
        return math.nan
    return (c_base - cost) / (c_base - c_sup)
