"""Which ``method=`` options fit a domain: the selectors that work with its policy's kind.

A selector says which policies it works with in its class attribute ``policy_kinds``
(:class:`shiv.selectors.base.QuerySelector`: both; :class:`shiv.selectors.Confidence`: a
classifier, since it needs a decision boundary). The refusal of a method that does not fit
lists every one that does (:func:`fitting_methods_text`), and the equal-budget sweep of any
domain (``conf/sweep/budget.yaml``) runs every one that can rank states
(:func:`budget_methods`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hydra.utils import get_class

#: Both kinds, for a selector that does not say (one outside ``QuerySelector``).
ALL_KINDS = ("classifier", "regressor")
#: Methods left out of an equal-budget sweep: DAgger scores every state alike, so at a budget
#: it asks random states (the sweep's reference, ``random``, already does).
NOT_AT_A_BUDGET = ("dagger",)


def methods_that_fit(policy_kind: str, schemas: Mapping[str, Any]) -> list[str]:
    """Every ``method=`` option of ``schemas`` (``shiv.app.config.METHOD_SCHEMAS``) whose
    selector works with a policy of ``policy_kind`` (``"classifier"`` or ``"regressor"``),
    in alphabetical order."""
    fitting = []
    for name, schema in sorted(schemas.items()):
        try:
            cls = get_class(schema._target_)
        except (ImportError, AttributeError, ValueError):
            continue  # a selector that cannot be imported is refused where it is chosen
        if policy_kind in getattr(cls, "policy_kinds", ALL_KINDS):
            fitting.append(name)
    return fitting


def fitting_methods_text(policy_kind: str, schemas: Mapping[str, Any]) -> str:
    """``method=a, b or c``: the methods that fit, for a refusal's last words."""
    names = methods_that_fit(policy_kind, schemas)
    if len(names) < 2:
        return f"method={''.join(names) or 'none'}"
    return f"method={', '.join(names[:-1])} or {names[-1]}"


def budget_methods(policy_kind: str, schemas: Mapping[str, Any]) -> str:
    """The methods of an equal-budget sweep for a policy of ``policy_kind``, as the
    sweeper's comma-separated list: random (the reference) first, then every method that
    fits and can rank states (a ``score``), but :data:`NOT_AT_A_BUDGET`."""
    names = ["random"]
    for name in methods_that_fit(policy_kind, schemas):
        cls = get_class(schemas[name]._target_)
        if name not in (*names, *NOT_AT_A_BUDGET) and callable(getattr(cls, "score", None)):
            names.append(name)
    return ",".join(names)


def register_resolvers(schemas: Mapping[str, Any]) -> None:
    """``${shiv_budget_methods:<policy kind>}`` for ``conf/sweep/budget.yaml``, over the
    method options in ``schemas`` (the live mapping: methods registered later count)."""
    from omegaconf import OmegaConf

    OmegaConf.register_new_resolver(
        "shiv_budget_methods", lambda kind: budget_methods(kind, schemas), replace=True
    )
