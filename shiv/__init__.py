"""shiv: online learning from demonstration with DAgger and SHIV (Laskey et al., ICRA 2016).

The public API, for a loop of your own (docs/library.md, "Use SHIV in your own loop"):

- :func:`compare` runs every selector beside random at equal budgets on your task and
  returns the runs, a table with intervals and the reproduction's equal-budget figure
  (:class:`Comparison`); it lives in the reproduction layer
  (:mod:`shiv.experiments.api.comparison`), whose measures and figure it uses, and loads it
  on first use.
- :class:`OnlineLearner` runs the whole online loop (paper Algorithm 1 with a selector);
  :class:`LearningRounds` gives the same loop one round at a time, for an outside driver.
- Selectors (paper Sec. IV, VI-B): :class:`SHIV`, :class:`AskAlways` (DAgger),
  :class:`RandomQuery`, :class:`NoveltyOCSVM`, :class:`MMD`, :class:`Confidence`,
  :class:`QueryByCommittee`; later gates :class:`EnsembleVariance`,
  :class:`SafetyClassifier`, :class:`NearestNeighbourDistance`; any object with
  ``fit(X, U, policy) -> self`` and ``is_risky(X)`` satisfies the :class:`Selector` protocol.
- :class:`KernelEngine` shares one cache of squared distances among kernel selectors.
- :class:`Supervisor`, :func:`collect_demonstrations` and :func:`rollout` work on any
  :class:`ShivEnv` (a Gymnasium environment with a supervisor and snapshots).
- :func:`evaluate` and :func:`supervisor_evaluation` measure a policy and the supervisor on
  evaluation episodes apart from learning; :func:`derive_seed` gives each stochastic piece
  of a loop of your own its seed.

Importing the library changes nothing global: the application's entry points (``shiv-run``,
the reproduction) apply :func:`shiv.app.memory.prefer_small_pages` themselves. The Hydra
application lives in :mod:`shiv.app`; the library's modules never import it, and this facade
reaches it (and the reproduction layer) only through :func:`compare`, when that is first used
(``tests/test_structure.py``: the facade is the top layer, and no module imports it).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

#: Where each public name lives. They are imported on first use (PEP 562), so that
#: ``import shiv.app.main`` (``shiv-run --help``) does not pay for scikit-learn, SciPy and
#: Gymnasium (1.9 s of a 2.7 s import here); ``from shiv import SHIV`` works as before.
_PUBLIC = {
    "ShivEnv": "shiv.domains.base",
    "Evaluation": "shiv.evaluation",
    "evaluate": "shiv.evaluation",
    "supervisor_evaluation": "shiv.evaluation",
    "KernelEngine": "shiv.kernels",
    "IterationResult": "shiv.learner",
    "OnlineLearner": "shiv.learner",
    "Trajectory": "shiv.rollout",
    "rollout": "shiv.rollout",
    "LearningRounds": "shiv.rounds",
    "derive_seed": "shiv.seeding",
    "ShivWarning": "shiv.notices",
    "MMD": "shiv.selectors",
    "SHIV": "shiv.selectors",
    "AskAlways": "shiv.selectors",
    "Confidence": "shiv.selectors",
    "EnsembleVariance": "shiv.selectors",
    "NearestNeighbourDistance": "shiv.selectors",
    "NoveltyOCSVM": "shiv.selectors",
    "QueryByCommittee": "shiv.selectors",
    "RandomQuery": "shiv.selectors",
    "SafetyClassifier": "shiv.selectors",
    "Selector": "shiv.selectors",
    "LabelRequest": "shiv.supervisor",
    "Supervisor": "shiv.supervisor",
    "collect_demonstrations": "shiv.supervisor",
    "Comparison": "shiv.experiments.api.comparison",
    "compare": "shiv.experiments.api.comparison",
}


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'shiv' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


class _Package(types.ModuleType):
    """``shiv.rollout`` is the function, as ``from shiv import rollout`` promises, though a
    submodule of that name exists: importing the submodule (which sets it as an attribute of
    its package) must not replace the function (``from shiv.rollout import ...`` and
    ``sys.modules`` still give the module)."""

    @property
    def rollout(self) -> Any:
        return __getattr__("rollout") if "rollout" not in vars(self) else vars(self)["rollout"]

    @rollout.setter
    def rollout(self, value: Any) -> None:
        if not isinstance(value, types.ModuleType):
            vars(self)["rollout"] = value


sys.modules[__name__].__class__ = _Package


def __dir__() -> list[str]:
    return sorted({*globals(), *_PUBLIC})


if TYPE_CHECKING:
    from shiv.domains.base import ShivEnv
    from shiv.evaluation import Evaluation, evaluate, supervisor_evaluation
    from shiv.experiments.api.comparison import Comparison, compare
    from shiv.kernels import KernelEngine
    from shiv.learner import IterationResult, OnlineLearner
    from shiv.notices import ShivWarning
    from shiv.rollout import Trajectory, rollout
    from shiv.rounds import LearningRounds
    from shiv.seeding import derive_seed
    from shiv.selectors import (
        MMD,
        SHIV,
        AskAlways,
        Confidence,
        EnsembleVariance,
        NearestNeighbourDistance,
        NoveltyOCSVM,
        QueryByCommittee,
        RandomQuery,
        SafetyClassifier,
        Selector,
    )
    from shiv.supervisor import LabelRequest, Supervisor, collect_demonstrations

__version__ = "0.1.0"

__all__ = [
    "MMD",
    "SHIV",
    "AskAlways",
    "Comparison",
    "Confidence",
    "EnsembleVariance",
    "IterationResult",
    "KernelEngine",
    "LabelRequest",
    "LearningRounds",
    "NearestNeighbourDistance",
    "NoveltyOCSVM",
    "OnlineLearner",
    "QueryByCommittee",
    "RandomQuery",
    "SafetyClassifier",
    "Selector",
    "ShivEnv",
    "ShivWarning",
    "Supervisor",
    "Trajectory",
    "Evaluation",
    "collect_demonstrations",
    "compare",
    "derive_seed",
    "evaluate",
    "rollout",
    "supervisor_evaluation",
]
