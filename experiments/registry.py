"""The paper's artifacts, one entry each: the single place the reproduction layer reads them from.

An :class:`Artifact` says everything fixed about a figure or table of Laskey et al. (ICRA 2016):
its name (also its sweep, ``conf/sweep/<name>.yaml``, and the stem of its files), how it is
aggregated (``kind``), its REPORT section (heading, the sentence on where our setup differs
from the authors'), the title drawn on its figure, and the paper's reported values with where
they come from. What is done with an artifact of a kind (its aggregation, its rows of
``summary.csv`` with their units and the paper's values, its REPORT section, its ablation
rows) is that kind's strategy object (:func:`shiv.experiments.artifacts.kind_of`), so a new
figure of an existing kind is an entry here plus its sweep YAML.

What each sweep runs (methods, seeds, Table I's bandwidths) is said once, in the sweep's YAML;
:func:`compose_sweep` reads it through Hydra's compose API, as ``shiv-run -m`` does.

The order of :data:`ARTIFACTS` is the order of the reproduction's stages, of ``summary.csv``
and of ``REPORT.md``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Literal

from hydra import compose, initialize_config_module
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from shiv.app.query_selection import FIG6_SELECTORS

#: How ``summary.csv`` states each quantity, and so how the report prints and compares it.
Unit = Literal[
    "fraction",  # a query reduction, 1 - L_SHIV / L_DAgger (printed in %)
    "normalised performance",  # (C_base - C) / (C_base - C_sup)
    "normalised performance difference",  # SHIV's minus its random control's (signed)
    "percent",  # a Fig. 6 rate, % of a roll-out's states or of its truly risky ones
    "percentage points",  # a difference of Fig. 6 rates (signed)
    "states labelled",  # a count of labels
    "success rate",  # a share of evaluation episodes that succeed (printed in %)
    "objects knocked off",  # a mean count per evaluation episode
    "trials",  # a count of trials (seeds)
    "enrichment",  # a ratio to a base rate (1: the base rate), printed as 2.1x
    "bandwidth",  # a kernel bandwidth sigma on standardised features (printed as given)
]
Kind = Literal[
    "learning_curve", "query_selection", "sigma_table", "sigma_procedure", "equal_budget"
]
NAN = float("nan")

#: The paper's thresholds of normalised performance besides the headline level (Sec. VI-A:
#: 0.95 throughout; Fig. 5's text also gives 0.9 and 0.8 for the needle).
PAPER_THRESHOLDS = (0.95, 0.9, 0.8)


@dataclass(frozen=True)
class Quantity:
    """One row of ``summary.csv``: its name, its unit and the paper's value (NaN if none);
    ``measure`` and ``of`` say what the summary computes for it (e.g. ``miss_rate`` of the
    selector ``shiv``, ``labels`` at sigma ``50``)."""

    name: str
    unit: Unit
    paper: float = NAN
    measure: str = ""
    of: str = ""

    def row(self, artifact: str, ours: float, low: float, high: float) -> dict[str, object]:
        """This quantity's row of ``summary.csv`` for ``artifact`` (the scale is added last)."""
        return {
            "artifact": artifact,
            "quantity": self.name,
            "unit": self.unit,
            "paper": self.paper,
            "ours": ours,
            "ci_low": low,
            "ci_high": high,
        }


@dataclass(frozen=True)
class Selector:
    """A bar of Fig. 6: the miss rate the paper reports and its standard error (percent);
    how it is named and drawn is :data:`shiv.experiments.artifacts.style.LOOKS`'."""

    paper_miss_rate: float
    paper_miss_rate_se: float


@dataclass(frozen=True, kw_only=True)
class Artifact:
    """A figure or table of the paper, as the reproduction builds and reports it."""

    name: str
    kind: Kind
    #: The REPORT section's heading.
    title: str
    #: A fact about where our setup differs from the authors'; ``{placeholders}`` are filled
    #: from the runs' results (:func:`shiv.experiments.report.document.run_facts`).
    setup: str
    #: The title drawn on the figure (learning curves).
    figure_title: str = ""
    #: Learning curves and equal-budget curves: the domain, which prefixes the artifact's
    #: quantity names.
    domain: str = ""
    #: Learning curves: the paper's query reduction at matched performance (Sec. VI-A).
    paper_reduction: float = NAN
    #: Fig. 6: the selectors in the paper's order of bars, with the paper's miss rates (the
    #: authors' plot data).
    selectors: Mapping[str, Selector] = field(default_factory=dict)
    #: Table I: sigma -> (final normalised performance, states labelled) as the paper gives.
    paper_table: Mapping[float, tuple[float, float]] = field(default_factory=dict)
    #: Learning curves: the task's outcome columns besides its cost (results.csv's
    #: evaluation columns, e.g. grasping's success rate), reported per method at the final
    #: iteration with the trials that need no labels.
    task_measures: tuple[str, ...] = ()
    #: What the quantities' names start with, where not the domain (``fig6``, ``table1``).
    quantity_prefix: str = ""

    def paper_ranking(self) -> list[str]:
        """Fig. 6: the selectors the paper has a bar of, from the fewest missed risky states to
        the most, the paper's."""
        reported = [s for s in self.selectors if not math.isnan(self.selectors[s].paper_miss_rate)]
        return sorted(reported, key=lambda s: self.selectors[s].paper_miss_rate)

    @property
    def prefix(self) -> str:
        """What the artifact's ``summary.csv`` quantities start with: ``quantity_prefix``, or
        the domain (learning curves)."""
        return self.quantity_prefix or self.domain


#: Fig. 6's bars as the paper reports them, per selector; which selectors and their order
#: are the application's :data:`shiv.app.config.FIG6_SELECTORS`. The peers' gates postdate
#: the paper: their bars have no paper value (NaN).
FIG6_PAPER: Mapping[str, Selector] = {
    "confidence": Selector(59, 2),
    "mmd": Selector(45, 4),
    "qbc": Selector(40, 4),
    "novelty": Selector(21, 1),
    "shiv": Selector(15, 2),
    "ensemble": Selector(NAN, NAN),
    "safedagger": Selector(NAN, NAN),
    "knn": Selector(NAN, NAN),
}

ARTIFACTS: tuple[Artifact, ...] = (
    Artifact(
        name="fig3_driving",
        kind="learning_curve",
        title="Fig. 3: driving (DAgger vs SHIV)",
        figure_title="Fig. 3: driving (HOG features)",
        domain="driving",
        paper_reduction=0.71,
        setup=(
            "Our supervisor is a finite-horizon search planner through a copy of the simulator, "
            "not the authors' driving supervisor, and our policy sees {feature_dim}-dimensional "
            "HOG features (paper: 27,926)."
        ),
    ),
    Artifact(
        name="fig4_grasping",
        kind="learning_curve",
        title="Fig. 4: grasping in clutter (DAgger vs SHIV)",
        figure_title="Fig. 4: grasping in clutter",
        domain="grasping",
        paper_reduction=0.64,
        task_measures=("eval_success_rate", "eval_knocked"),
        setup=(
            "Our supervisor is a scripted demonstrator with human-like noise in a pymunk "
            "simulation, where the paper's was a human with a game pad in Box2D."
        ),
    ),
    Artifact(
        name="fig5_needle",
        kind="learning_curve",
        title="Fig. 5: needle insertion (DAgger vs SHIV)",
        figure_title="Fig. 5: needle insertion",
        domain="needle",
        paper_reduction=0.67,
        setup=(
            "The surgeon's recordings are not public: our D0 holds {d0_size} states from "
            "synthetic noisy demonstrations, and our needle moves by the exponential map on "
            "SE(3) with small noise."
        ),
    ),
    Artifact(
        name="fig6_query_selection",
        kind="query_selection",
        quantity_prefix="fig6",
        title="Fig. 6: query selection on driving",
        selectors={name: FIG6_PAPER[name] for name in FIG6_SELECTORS},
        setup=(
            "Truly risky states are those where the D0 policy's control differs from our search "
            "supervisor's, over {n_seeds} tracks (paper: 50)."
        ),
    ),
    Artifact(
        name="table1_sigma_sensitivity",
        kind="sigma_table",
        quantity_prefix="table1",
        title="Table I: SHIV's sensitivity to sigma (driving)",
        paper_table={
            1.0: (1.0, 4122),
            50.0: (1.0, 3864),
            150.0: (1.0, 1859),
            200.0: (0.96, 1524),
            250.0: (0.94, 1536),
            350.0: (0.45, 521),
        },
        setup=(
            "Each sigma runs SHIV for {iterations} iterations on {n_seeds} tracks "
            "(paper: 6 iterations, 40 tracks) with our search supervisor."
        ),
    ),
    Artifact(
        name="sigma_procedure",
        kind="sigma_procedure",
        title="The paper's sigma procedure beside the paper's sigma (Sec. VI)",
        setup=(
            "The paper's values were tuned on its own feature spaces and supervisors; here the "
            "same procedure (one SHIV trial of {iterations} iterations per grid point, on a "
            "development trial) runs on our standardised features and our supervisors. The "
            "paper's values stay the defaults of every other artifact."
        ),
    ),
)
#: The equal-budget learning curves, after the paper's artifacts (the paper has no such
#: experiment, so they have no paper values): every selector at the same budgets as random.
EQUAL_BUDGET_DOMAINS = ("driving", "grasping", "needle")
ARTIFACTS += tuple(
    Artifact(
        name=f"budget_{domain}",
        kind="equal_budget",
        domain=domain,
        title=f"Equal-budget learning curves: {domain} (every selector against random)",
        figure_title=f"Equal budgets, {domain}: each selector against random asking as many",
        setup=(
            "Not in the paper, which compares selectors only at their own query rates: here "
            "every selector asks the same share of each roll-out (its highest-scoring states), "
            "over {n_seeds} seeds."
        ),
    )
    for domain in EQUAL_BUDGET_DOMAINS
)
#: Driving's equal-budget rows under a supervisor DAgger can match (the supervisor ablation's):
#: does "no selector beats random in driving" hold where DAgger does reach its supervisor?
ARTIFACTS += (
    Artifact(
        name="budget_driving_centre",
        kind="equal_budget",
        domain="driving",
        quantity_prefix="driving_centre",
        title="Equal-budget learning curves: driving under a supervisor DAgger can match",
        figure_title="Equal budgets, driving, the centre-weighted supervisor: against random",
        setup=(
            "The supervisor's objective adds a centre-line weight of 0.25 and looks 3 steps "
            "ahead (the supervisor calibration's best DAgger); the default drives the road's "
            "edge. SHIV, novelty and random at 15 and 40 % of each roll-out, over {n_seeds} "
            "seeds."
        ),
    ),
)
BY_NAME: dict[str, Artifact] = {a.name: a for a in ARTIFACTS}
#: What each scope of the reproduction runs: ``paper``, the paper's own artifacts (Fig. 3-5
#: with their random controls, Fig. 6 with its equal-budget curves, Table I, the sigma
#: procedure); ``study``, those and the equal-budget learning curves (and, in the pipeline,
#: every ablation with its random control and the confirmation on fresh seeds).
SCOPES: dict[str, tuple[str, ...]] = {
    "paper": tuple(a.name for a in ARTIFACTS if a.kind != "equal_budget"),
    "study": tuple(a.name for a in ARTIFACTS),
}
NAMES: tuple[str, ...] = tuple(BY_NAME)
LEARNING_CURVES: tuple[str, ...] = tuple(a.name for a in ARTIFACTS if a.kind == "learning_curve")


def artifact(name: str) -> Artifact:
    """The registry's entry ``name``; a ``KeyError`` naming the choices otherwise."""
    if name not in BY_NAME:
        raise KeyError(f"unknown artifact {name!r}; choose one of {sorted(BY_NAME)}")
    return BY_NAME[name]


# --- the sweeps, as Hydra composes them ----------------------------------------------------


@dataclass(frozen=True)
class SweepSpec:
    """The parts of a composed sweep the reproduction plans with: the sweeper's parameters
    (unexpanded, e.g. ``range(0,40)``), the job subdirectory pattern (unresolved), and whether
    it aggregates itself when it ends (the ``aggregate`` callback)."""

    params: Mapping[str, str]
    subdir: str | None
    aggregates: bool


@cache
def compose_sweep(name: str) -> SweepSpec:
    """``config`` with ``sweep=<name>``, composed as ``shiv-run -m sweep=<name>`` composes it.

    Composed once per process: with Hydra's global state set up and cleared around it, or,
    where the caller has set it up (the reproduction composes its jobs inside one
    ``initialize_config_module``, and its report may ask for a sweep it did not plan), with
    the caller's.
    """
    from hydra.core.global_hydra import GlobalHydra

    from shiv.app.config import register_configs

    register_configs()
    overrides = [f"sweep={name}"]
    if GlobalHydra.instance().is_initialized():
        cfg = compose("config", overrides=overrides, return_hydra_config=True)
    else:
        with initialize_config_module(config_module="shiv.conf", version_base=None):
            cfg = compose("config", overrides=overrides, return_hydra_config=True)
    hydra = cfg.hydra
    params = OmegaConf.to_container(hydra.sweeper.params, resolve=False) or {}
    subdir = OmegaConf.to_container(hydra.sweep, resolve=False).get("subdir")
    return SweepSpec(
        params={str(k): str(v) for k, v in params.items()},
        subdir=None if subdir is None else str(subdir),
        aggregates="aggregate" in (hydra.callbacks or {}),
    )


def expand(key: str, value: str) -> list[str]:
    """The values a sweeper parameter takes (``range(a,b)``, ``a,b,c``, ``x``), as Hydra's
    basic sweeper expands them."""
    (override,) = OverridesParser.create().parse_overrides([f"{key}={value}"])
    if override.is_sweep_override():
        return [str(v) for v in override.sweep_string_iterator()]
    return [str(override.value())]


def jobs(params: Mapping[str, str]) -> list[dict[str, str]]:
    """Every job of a sweep with sweeper parameters ``params``: the product of their values,
    in the basic sweeper's order (the first parameter varies slowest)."""
    keys = list(params)
    values = [expand(k, params[k]) for k in keys]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]


def swept_values(name: str, key: str) -> list[str]:
    """The values sweep ``name`` gives parameter ``key`` (e.g. Table I's ``method.sigma``)."""
    return expand(key, compose_sweep(name).params[key])
