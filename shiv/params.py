"""The range checks of the library's constructor parameters, in one form.

Every class of the library (the query selectors, :class:`shiv.kernels.KernelEngine`) keeps
scikit-learn's convention: ``__init__`` only stores its parameters and a public
``check_params()`` checks them, called first thing by ``fit``. A bad value raises
:class:`InvalidParameterError`, which names the parameter, the value and what is allowed,
so a caller that builds the object from its own settings (the Hydra application builds it
from the config before any work is done) can report the value under its own key without
repeating the rule. Bounds go through :func:`sklearn.utils.check_scalar`; these helpers
add what it leaves out: booleans are not numbers here, and NaN or infinity is never in range
(``check_scalar`` lets NaN through every bound).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection
from typing import Any


def check_scalar(*args: Any, **kwargs: Any) -> Any:
    """:func:`sklearn.utils.check_scalar`, imported on first use (not with this module: the
    config schemas import it, and ``shiv-run --help`` need not load scikit-learn)."""
    from sklearn.utils import check_scalar as check

    return check(*args, **kwargs)


_BOUNDS = {"neither": ("(", ")"), "left": ("[", ")"), "right": ("(", "]"), "both": ("[", "]")}


def is_finite_number(value: Any) -> bool:
    """True for a real number that is finite: int, float or a numpy scalar, never a bool
    (a bool is no number here), a string, None, NaN or infinity."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    return math.isfinite(float(value))


class InvalidParameterError(ValueError):
    """A parameter outside what is allowed: ``name``, ``value`` and ``allowed`` (in words)."""

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name}={value!r} is not allowed: {allowed}")


def _describe(kind: str, low: float | None, high: float | None, closed: str) -> str:
    if high is None:
        return f"{kind} {'>=' if closed in ('left', 'both') else '>'} {low:g}"
    left, right = _BOUNDS[closed]
    return f"{kind} in {left}{low:g}, {high:g}{right}"


def check_real(
    value: Any,
    name: str,
    *,
    low: float,
    high: float | None = None,
    closed: str = "neither",
    note: str = "",
) -> float:
    """``value`` as a float: a finite real number in the interval ``low``..``high``.

    ``closed`` says which ends belong to the interval, as ``check_scalar``'s
    ``include_boundaries`` ("neither", "left", "right", "both"); ``high=None``: no upper
    bound (then "left" or "neither"). ``note`` is appended to what is allowed (why).
    """
    allowed = _describe("a finite number", low, high, closed) + (f" ({note})" if note else "")
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise InvalidParameterError(name, value, allowed)
    try:
        check_scalar(
            value, name, numbers.Real, min_val=low, max_val=high, include_boundaries=closed
        )
    except ValueError as err:
        raise InvalidParameterError(name, value, allowed) from err
    return float(value)


def check_int(value: Any, name: str, *, low: int, note: str = "") -> int:
    """``value`` as an int: an integer (not a bool) >= ``low``."""
    allowed = _describe("an integer", low, None, "left") + (f" ({note})" if note else "")
    if isinstance(value, bool):
        raise InvalidParameterError(name, value, allowed)
    try:
        check_scalar(value, name, numbers.Integral, min_val=low, include_boundaries="left")
    except (TypeError, ValueError) as err:
        raise InvalidParameterError(name, value, allowed) from err
    return int(value)


def check_choice(value: Any, name: str, options: Collection[str]) -> str:
    """``value`` itself, if it is one of the strings ``options``."""
    if not isinstance(value, str) or value not in options:
        raise InvalidParameterError(name, value, f"one of {tuple(options)}")
    return value
