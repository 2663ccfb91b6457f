"""``shiv.compare``: every selector against random at equal budgets on your own task, in one call.

Whether a query selector beats asking as many random states depends on the task (the
reproduction: yes on the needle, no in driving and grasping; README, "What the reproduction
finds"). :func:`compare` answers it on any :class:`shiv.ShivEnv` with the reproduction's own
pieces, so the numbers mean what the reproduction's mean:

- each run is the library's :class:`shiv.OnlineLearner` with the learner's budget (a share of
  each roll-out, ``budget=b``, or a number of labels per iteration, ``budget_labels=n``),
  D0 from the env's demonstrator, C_sup from its supervisor, evaluation episodes and the
  audit, each stochastic piece seeded from the run's seed (:func:`shiv.derive_seed`) as
  ``shiv-run`` seeds it;
- its rows are results.csv's (:func:`shiv.app.results.iteration_rows`);
- the curves, points, differences against random (paired by seed, averaged over the online
  iterations, with a seed-bootstrap interval) and the figure are the equal-budget artifact's
  (:mod:`shiv.experiments.artifacts.equal_budget`, on :mod:`shiv.experiments.measures` and
  :mod:`shiv.normalise`), with the bootstrap streams ``shiv-run -m sweep=budget`` uses for a
  domain of the same name.

Random is the reference at every budget: :class:`shiv.RandomQuery` asking as many states,
drawn at random. Seeds run in parallel (``n_jobs``, joblib), with a progress bar on a
terminal.
"""

from __future__ import annotations

import copy
import inspect
import logging
import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from omegaconf import OmegaConf
from sklearn.base import clone, is_classifier

from shiv.app.builders import make_selector
from shiv.app.config import METHOD_SCHEMAS, read_yaml_mapping
from shiv.app.methods import budget_methods, methods_that_fit
from shiv.app.results import RunFacts, iteration_rows, parameter_columns
from shiv.app.run_identity import config_fingerprint
from shiv.atomic import save_figure_atomic, write_csv_atomic
from shiv.evaluation import supervisor_evaluation
from shiv.experiments.artifacts.equal_budget import (
    REFERENCE,
    against_random,
    budget_curves,
    budget_label,
    budget_points,
    equal_budget_figure,
    with_budget_performance,
)
from shiv.experiments.artifacts.style import label, ordered
from shiv.experiments.measures import N_BOOT, verdict_against
from shiv.kernels import KernelEngine
from shiv.learner import OnlineLearner, check_env, check_policy_fits_controls
from shiv.normalise import can_normalise
from shiv.params import check_int
from shiv.rounds import check_budget, check_budget_labels, reported_reasons
from shiv.seeding import derive_seed
from shiv.selectors import RandomQuery
from shiv.supervisor import collect_demonstrations, supervisor_cost

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from shiv.domains.base import ShivEnv

log = logging.getLogger(__name__)

#: The budgets of ``sweep=budget`` (conf/sweep/budget.yaml), when none is given.
DEFAULT_BUDGETS = (0.05, 0.15, 0.4)
#: results.csv's ``scale`` for the runs of :func:`compare` (neither the paper's sizes nor a
#: smoke test's: the caller's).
SCALE = "compare"
#: What the table's verdict says of random itself.
REFERENCE_VERDICT = "the reference"
#: Below this many seeds the table says its intervals are too narrow (a percentile bootstrap
#: of n seeds draws from only C(2n - 1, n) distinct resamples: 10 for 3 seeds, 126 for 5).
FEW_SEEDS = 10

TABLE_COLUMNS = [
    "selector",
    "budget",
    "budget_labels",
    "labels",
    "labels_per_iteration",
    "final",
    "final_low",
    "final_high",
    "online_mean",
    "online_mean_low",
    "online_mean_high",
    "minus_random",
    "minus_random_low",
    "minus_random_high",
    "n_seeds",
    "verdict",
]


# --- what to run ------------------------------------------------------------------------


@dataclass(frozen=True)
class _Spec:
    """How one selector is built for a run: from a ``method=`` config (``method``: its
    resolved keys) or as a fresh clone of the caller's object (``selector``)."""

    name: str
    method: dict[str, Any] | None = None
    selector: Any = None

    def target(self, built: Any) -> str:
        """The selector's class as results.csv's ``method._target_`` names it: the method
        config's own, else the class's module path."""
        return self.method["_target_"] if self.method is not None else _target(built)


@dataclass(frozen=True)
class _Setup:
    """Everything a run needs besides its seed, selector and budget (pickled to workers)."""

    env: Any
    policy: Any
    specs: dict[str, _Spec]
    name: str
    iterations: int
    horizon: int
    demonstrations: int
    demo_horizon: int
    eval_episodes: int
    eval_horizon: int | None
    supervisor_episodes: int
    audit: bool


@dataclass(frozen=True)
class _Job:
    selector: str
    seed: int
    budget: float | None
    budget_labels: int | None


def _is_env(env: Any) -> bool:
    """Whether ``env`` is an environment (not a factory of one, such as its class)."""
    return (
        not isinstance(env, type)
        and callable(getattr(env, "reset", None))
        and callable(getattr(env, "step", None))
    )


def _make_env(env: Any, seed: int) -> ShivEnv:
    """The run's environment: ``env(seed)`` for a factory (the trial of seed ``seed``), a
    copy of ``env`` for an environment (every seed then runs its trial)."""
    made = copy.deepcopy(env) if _is_env(env) else env(seed)
    check_env(made)
    return made


def _engine(selector: Any, env: ShivEnv, seed: int) -> KernelEngine:
    """A kernel engine of the run's own, with the caller's settings if the selector came
    with one, else the defaults ``shiv-run`` uses for a domain without ``domain.kernel``
    keys (its Nystroem landmarks seeded from the run's seed)."""
    given = getattr(selector, "engine", None)
    if isinstance(given, KernelEngine):
        keys = inspect.signature(KernelEngine).parameters
        return KernelEngine(**{k: getattr(given, k) for k in keys})
    return KernelEngine(
        feature_weights=env.feature_weights, approx_seed=derive_seed(seed, "nystroem")
    )


def _selector(spec: _Spec, job: _Job, env: ShivEnv) -> Any:
    """The run's unfitted selector: random asks as many states at random as the others at
    the same budget; a method config is built as ``shiv-run`` builds it; an object is cloned
    and gets the run's engine and a seed derived from the run's (``derive_seed(seed,
    "selector")``, as ``shiv-run`` gives one)."""
    seed = derive_seed(job.seed, "selector")
    if spec.name == REFERENCE:
        # Under budget_labels every RandomQuery asks min(n, T) random states (its score is a
        # random order); rate=1.0 files them all under its reason "random".
        rate = job.budget if job.budget is not None else 1.0
        return RandomQuery(rate=rate, random_state=seed)
    if spec.method is not None:
        method = OmegaConf.create(spec.method)
        return make_selector(method, _engine(None, env, job.seed), job.seed)
    selector = clone(spec.selector, safe=False)  # a deep copy if no scikit-learn estimator
    params = selector.get_params(deep=False) if hasattr(selector, "get_params") else {}
    if "engine" in params:
        selector.set_params(engine=_engine(spec.selector, env, job.seed))
    if "random_state" in params:
        selector.set_params(random_state=seed)
    return selector


def _policy(policy: Any, seed: int) -> Any:
    """A fresh clone of the caller's estimator; an unset ``random_state`` (e.g. LinearSVC's)
    derived from the run's seed and a Gram-matrix SVM's cache of its own, as ``shiv-run``
    builds a policy (:func:`shiv.app.builders.build_policy`)."""
    estimator = clone(policy)
    params = estimator.get_params()
    if "random_state" in params and params["random_state"] is None:
        estimator.set_params(random_state=derive_seed(seed, "policy"))
    if "gram_cache" in params:
        from shiv.policies.gram_svm import GramCache

        estimator.set_params(gram_cache=GramCache())
    return estimator


def _plain(params: Mapping[str, Any]) -> dict[str, Any]:
    """The scalar parameters of an estimator or selector, as config values (numpy scalars
    as Python's; objects, arrays and lists left out)."""
    out = {}
    for key, value in params.items():
        if isinstance(value, np.generic):
            value = value.item()
        if value is None or isinstance(value, bool | int | float | str):
            out[key] = value
    return out


def _target(obj: Any) -> str:
    cls = obj if isinstance(obj, type) else type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


def _run_config(setup: _Setup, env: ShivEnv, job: _Job, selector: Any) -> Any:
    """The run as a config shaped like ``shiv-run``'s, for results.csv's identity and
    parameter columns (``domain.env._target_`` names the env's class, which gives the
    cost's unit)."""
    params = selector.get_params(deep=False) if hasattr(selector, "get_params") else {}
    kind = "classifier" if is_classifier(setup.policy) else "regressor"
    return OmegaConf.create(
        {
            "domain": {"name": setup.name, "env": {"_target_": _target(env)}},
            "method": {
                "name": job.selector,
                "_target_": setup.specs[job.selector].target(selector),
                **_plain(params),
                "budget": job.budget,
                "budget_labels": job.budget_labels,
            },
            "policy": {
                "name": type(setup.policy).__name__,
                "kind": kind,
                "estimator": {
                    "_target_": _target(setup.policy),
                    **_plain(setup.policy.get_params()),
                },
            },
            "seed": job.seed,
            "scale": {"name": SCALE},
            "iterations": setup.iterations,
            "horizon": setup.horizon,
            "demo_episodes": setup.demonstrations,
            "demo_horizon": setup.demo_horizon,
            "eval_episodes": setup.eval_episodes,
            "eval_horizon": setup.eval_horizon,
            "audit": setup.audit,
            "supervisor_episodes": setup.supervisor_episodes,
        }
    )


def _run(setup: _Setup, job: _Job) -> list[dict[str, Any]]:
    """One learning run (selector, budget, seed): its results.csv rows, as ``shiv-run``
    makes them (:func:`shiv.app.run.learn_online`), with ``budget_labels`` beside
    ``budget``."""
    env = _make_env(setup.env, job.seed)
    seed = job.seed
    X0, U0 = collect_demonstrations(env, setup.demonstrations, setup.demo_horizon, seed)
    c_sup = supervisor_cost(env, setup.supervisor_episodes, setup.horizon, seed)
    eval_horizon = setup.eval_horizon or setup.horizon
    c_sup_eval = supervisor_evaluation(env, setup.eval_episodes, eval_horizon, seed).mean
    selector = _selector(setup.specs[job.selector], job, env)
    budget = job.budget if job.budget is not None else job.budget_labels
    facts = RunFacts(
        d0_size=len(X0),
        supervisor_cost=c_sup,
        demonstration_s=0.0,
        flag_reasons=reported_reasons(selector, budget),
        budget=float("nan") if job.budget is None else float(job.budget),
        supervisor_eval_cost=float(c_sup_eval),
    )
    cfg = _run_config(setup, env, job, selector)
    what = f"{job.budget_labels} labels" if job.budget is None else f"{budget_label(budget)} %"
    learner = OnlineLearner(
        env,
        _policy(setup.policy, seed),
        selector,
        iterations=setup.iterations,
        horizon=setup.horizon,
        seed=seed,
        progress=False,
        description=f"{setup.name}/{job.selector} at {what} seed {seed}",
        keep_trajectories=False,
        budget=job.budget,
        budget_labels=job.budget_labels,
        audit=setup.audit,
        eval_episodes=setup.eval_episodes,
        eval_horizon=setup.eval_horizon,
        reference_cost=c_sup,
    )
    history = learner.learn(X0, U0)
    rows = iteration_rows(cfg, env, history, facts, config_fingerprint(cfg), parameter_columns(cfg))
    env.close()
    labels = np.nan if job.budget_labels is None else job.budget_labels
    return [_after(row, "budget", "budget_labels", labels) for row in rows]


def _after(row: dict[str, Any], key: str, new: str, value: Any) -> dict[str, Any]:
    """``row`` with ``new: value`` placed right after ``key``."""
    out = {}
    for k, v in row.items():
        out[k] = v
        if k == key:
            out[new] = value
    return out


# --- the result ---------------------------------------------------------------------------


@dataclass
class Comparison:
    """What :func:`compare` measured.

    Attributes
    ----------
    runs : DataFrame
        One row per run x iteration, results.csv's columns (``method`` is the selector's
        name, ``budget`` the share asked, NaN under ``budget_labels``, the number of labels
        per iteration; NaN under a share).
    table : DataFrame
        Per selector (random first) and budget (:data:`TABLE_COLUMNS`): ``labels`` (online
        labels of the final policy, mean over seeds), ``labels_per_iteration``, ``final``
        and ``online_mean`` normalised performance (the final policy's, and each seed's mean
        over the online iterations 1..K), each with its 95 % seed-bootstrap interval
        (``_low``, ``_high``), ``minus_random`` (normalised performance minus random's at
        the same budget, paired by seed, mean over the online iterations) with its interval,
        ``n_seeds`` and ``verdict``.
    curves, points, versus : DataFrame
        The equal-budget figure's CSVs (``budget_<name>.csv``, ``_points.csv``,
        ``_vs_random.csv``: :mod:`shiv.experiments.artifacts.equal_budget`); their ``budget``
        is the share, or under ``budget_labels`` the number of labels per iteration.
    name : str
        The task's name (the files' stem: ``budget_<name>``).
    budget_axis : "share" or "labels"
    normalisable : bool
        Whether C_base - C_sup is large enough to normalise by
        (:func:`shiv.normalise.can_normalise`); if not, the D0 policy already matches the
        supervisor and nothing is compared.
    c_base, c_sup : float
        The D0 policy's and the supervisor's mean cost over the seeds (the normalisation).
    sizes : dict
        ``iterations``, ``horizon`` and ``demonstrations``, for the table's head.
    """

    runs: pd.DataFrame
    table: pd.DataFrame
    curves: pd.DataFrame
    points: pd.DataFrame
    versus: pd.DataFrame
    name: str
    budget_axis: str
    normalisable: bool
    c_base: float
    c_sup: float
    sizes: dict[str, int] = field(default_factory=dict)

    @cached_property
    def figure(self) -> Figure:
        """The reproduction's equal-budget figure (two panels: the final policy, and the mean
        over the online iterations), drawn from :attr:`points`."""
        return equal_budget_figure(
            self.points,
            f"Equal budgets: {self.name}",
            note="drawn by shiv.compare; each interval holds for its own quantity (not "
            "family-wise)",
            budget_axis=self.budget_axis,
        )

    @property
    def stem(self) -> str:
        """The files' stem: ``budget_<name>``, the name made safe for a file name."""
        return "budget_" + re.sub(r"[^\w.-]+", "_", self.name)

    def to_csv(self, directory: str | Path) -> dict[str, Path]:
        """Write the runs (``results.csv``), the table (``table.csv``), the figure's CSVs
        (``budget_<name>.csv``, ``_points.csv``, ``_vs_random.csv``) and its PNG
        (``budget_<name>.png``) into ``directory`` (made if needed), each atomically;
        returns the paths by what they hold."""
        out = Path(directory)
        paths = {
            "runs": write_csv_atomic(self.runs, out / "results.csv"),
            "table": write_csv_atomic(self.table, out / "table.csv"),
            "curves": write_csv_atomic(self.curves, out / f"{self.stem}.csv"),
            "points": write_csv_atomic(self.points, out / f"{self.stem}_points.csv"),
            "versus": write_csv_atomic(self.versus, out / f"{self.stem}_vs_random.csv"),
        }
        paths["figure"] = save_figure_atomic(self.figure, out / f"{self.stem}.png")
        return paths

    def __str__(self) -> str:
        return format_table(self)


def _budget_text(row: Any) -> str:
    if math.isfinite(row.budget_labels):
        return f"{int(row.budget_labels)} per iteration"
    return f"{budget_label(row.budget)} %"


def _interval(mean: float, low: float, high: float, signed: bool = False) -> str:
    if not math.isfinite(mean):
        return "n/a"
    form = "{:+.3f}" if signed else "{:.3f}"
    text = form.format(mean)
    if math.isfinite(low) and math.isfinite(high):
        text += f" [{form.format(low)}, {form.format(high)}]"
    return text


def format_table(result: Comparison) -> str:
    """The table as the console shows it: a head saying what is measured, then one line per
    selector and budget."""
    sizes = result.sizes
    seeds = int(result.table["n_seeds"].max()) if not result.table.empty else 0
    head = (
        f"{result.name}: every selector against random at equal budgets; {seeds} seeds, "
        f"{sizes.get('iterations', '?')} iterations of {sizes.get('horizon', '?')} steps, "
        f"D0 of {sizes.get('demonstrations', '?')} demonstrations\n"
        "normalised performance (1 = the supervisor, 0 = the D0 policy): mean over seeds "
        "[95 % bootstrap interval over seeds]; minus random: paired by seed, at the same "
        "budget, mean over the online iterations"
    )
    if not result.normalisable:
        return (
            f"{head}\nnothing to compare: the D0 policy already matches the supervisor "
            f"(C_base {result.c_base:.4g}, C_sup {result.c_sup:.4g}); normalised performance is "
            "undefined (a longer horizon, more iterations or fewer demonstrations give the "
            "learner room)"
        )
    rows = [
        ("selector", "budget", "labels", "final", "mean over iterations", "minus random", "verdict")
    ]
    for r in result.table.itertuples():
        rows.append(
            (
                label(r.selector),
                _budget_text(r),
                f"{r.labels:.0f}" if math.isfinite(r.labels) else "n/a",
                _interval(r.final, r.final_low, r.final_high),
                _interval(r.online_mean, r.online_mean_low, r.online_mean_high),
                _interval(r.minus_random, r.minus_random_low, r.minus_random_high, signed=True)
                if r.selector != REFERENCE
                else "",
                r.verdict,
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    foot = [
        "intervals are per comparison, not family-wise: among many selectors and budgets "
        "about one in twenty excludes zero by chance"
    ]
    if seeds < FEW_SEEDS:
        foot.append(
            f"only {seeds} seeds: their bootstrap has {math.comb(2 * seeds - 1, seeds)} distinct "
            "resamples, so its intervals are too narrow to rest a claim on (use more seeds)"
        )
    return "\n".join([head, *(line.rstrip() for line in lines), *foot])


def _table(
    frame: pd.DataFrame,
    points: pd.DataFrame,
    versus: pd.DataFrame,
    budgets: list[float],
    labels_mode: bool,
    normalisable: bool,
) -> pd.DataFrame:
    """Per selector and budget: labels, final and online-mean performance, minus random."""
    last = int(frame["iteration"].max())
    key = "budget_labels" if labels_mode else "budget"
    asking = frame[frame["iteration"] < last]
    rows = []
    for selector in ordered(frame["method"].unique()):
        for budget in budgets:
            at = points[(points["selector"] == selector) & np.isclose(points["budget"], budget)]
            final = at[at["measure"] == "final"]
            online = at[at["measure"] == "online_mean"]
            if final.empty:
                continue
            f, o = final.iloc[0], online.iloc[0]
            runs = asking[(asking["method"] == selector) & np.isclose(asking[key], budget)]
            vs = versus[(versus["selector"] == selector) & np.isclose(versus["budget"], budget)]
            diff = vs.iloc[0] if len(vs) else None
            if selector == REFERENCE:
                verdict = REFERENCE_VERDICT
            elif not normalisable:
                verdict = "nothing to compare"
            else:
                verdict = verdict_against(
                    diff["ci_low"], diff["ci_high"], label(selector), "random"
                )
            nan = float("nan")
            rows.append(
                {
                    "selector": selector,
                    "budget": nan if labels_mode else float(budget),
                    "budget_labels": float(budget) if labels_mode else nan,
                    "labels": float(f["labels_mean"]),
                    "labels_per_iteration": float(runs["n_queried"].mean()) if len(runs) else nan,
                    "final": float(f["mean"]),
                    "final_low": float(f["ci_low"]),
                    "final_high": float(f["ci_high"]),
                    "online_mean": float(o["mean"]),
                    "online_mean_low": float(o["ci_low"]),
                    "online_mean_high": float(o["ci_high"]),
                    "minus_random": nan if diff is None else float(diff["difference"]),
                    "minus_random_low": nan if diff is None else float(diff["ci_low"]),
                    "minus_random_high": nan if diff is None else float(diff["ci_high"]),
                    "n_seeds": int(f["n_seeds"]),
                    "verdict": verdict,
                }
            )
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


# --- the call -----------------------------------------------------------------------------


def _method_spec(name: str, sigma: float, sigma_r: float, eps: Any) -> _Spec:
    """Selector ``name`` as ``method=<name>`` builds it (its schema, then its YAML's values:
    e.g. ``shiv_code_b``'s carve-out), with ``sigma``, ``sigma_r`` and ``eps`` in the place of
    a domain's."""
    context = OmegaConf.create({"domain": {"sigma": sigma, "sigma_r": sigma_r, "eps": eps}})
    context.method = OmegaConf.structured(METHOD_SCHEMAS[name])
    given = read_yaml_mapping(resources.files("shiv.conf") / "method" / f"{name}.yaml") or {}
    given.pop("defaults", None)
    context.method = OmegaConf.merge(context.method, given)
    method = OmegaConf.to_container(context.method, resolve=True)
    return _Spec(name, method=method)


def _specs(
    selectors: Mapping[str, Any] | Iterable[str] | None,
    kind: str,
    sigma: float,
    sigma_r: float,
    eps: Any,
) -> dict[str, _Spec]:
    """Random first, then each selector: names of ``method=`` options, or objects by name."""
    if selectors is None:
        names = [n for n in budget_methods(kind, METHOD_SCHEMAS).split(",") if n != REFERENCE]
        selectors = names
    specs = {REFERENCE: _Spec(REFERENCE)}
    if isinstance(selectors, Mapping):
        items = list(selectors.items())
    elif isinstance(selectors, str):
        items = [(selectors, selectors)]
    else:
        items = [(name, name) for name in selectors]
    fitting = methods_that_fit(kind, METHOD_SCHEMAS)
    for name, selector in items:
        if not isinstance(name, str) or not name:
            raise TypeError(f"selectors: {name!r} is no name; name each selector with a string")
        if name == REFERENCE:
            if selector is None or isinstance(selector, RandomQuery) or selector == REFERENCE:
                continue  # the reference is always compare's own, at every budget
            raise ValueError(
                f"selectors: 'random' names the reference (random states, as many as the others "
                f"ask at each budget); name {type(selector).__name__} otherwise"
            )
        if isinstance(selector, str):
            if selector not in fitting:
                raise ValueError(
                    f"selectors: {selector!r} is no method that fits a {kind} policy; one of "
                    f"{', '.join(n for n in fitting if n != REFERENCE)}, or a selector object"
                )
            specs[name] = _method_spec(selector, sigma, sigma_r, eps)
        else:
            specs[name] = _Spec(name, selector=selector)
    if len(specs) < 2:
        raise ValueError("selectors: none to compare with random")
    return specs


def _budgets(budgets: Any, budget_labels: Any) -> tuple[list[float] | None, list[int] | None]:
    """The shares (or None) and the numbers of labels per iteration (or None), checked."""
    if budgets is not None and budget_labels is not None:
        raise ValueError(
            "budgets and budget_labels: give one, shares of each roll-out (budgets) or "
            "numbers of labels per iteration (budget_labels)"
        )
    if budget_labels is not None:
        counts = [budget_labels] if np.isscalar(budget_labels) else list(budget_labels)
        counts = sorted({check_int(n, "budget_labels", low=1) for n in counts})
        if not counts:
            raise ValueError("budget_labels: give at least one number of labels per iteration")
        return None, counts
    shares = DEFAULT_BUDGETS if budgets is None else budgets
    shares = [shares] if np.isscalar(shares) else list(shares)
    shares = sorted({round(float(check_budget(b, RandomQuery())), 6) for b in shares})
    if not shares:
        raise ValueError("budgets: give at least one share of each roll-out")
    return shares, None


def _check_specs(specs: dict[str, _Spec], env: ShivEnv, seed: int, labels: bool) -> None:
    """Build each selector once before any work: a bad parameter, or a selector that cannot
    rank states, fails here in one line."""
    job = _Job("", seed, None if labels else 1.0, 1 if labels else None)
    for spec in specs.values():
        selector = _selector(spec, job, env)
        if hasattr(selector, "check_params"):
            selector.check_params()
        if labels:
            check_budget_labels(1, selector)
        else:
            check_budget(1.0, selector)


def compare(
    env: ShivEnv | Callable[[int], ShivEnv],
    policy: Any,
    selectors: Mapping[str, Any] | Iterable[str] | None = None,
    *,
    horizon: int,
    budgets: float | Iterable[float] | None = None,
    budget_labels: int | Iterable[int] | None = None,
    seeds: Iterable[int] = range(10),
    iterations: int = 10,
    demonstrations: int = 2,
    demo_horizon: int | None = None,
    eval_episodes: int = 5,
    eval_horizon: int | None = None,
    supervisor_episodes: int = 1,
    audit: bool = True,
    sigma: float | None = None,
    sigma_r: float | None = None,
    eps: Any = None,
    name: str | None = None,
    n_jobs: int = 1,
    progress: bool = True,
    n_boot: int = N_BOOT,
) -> Comparison:
    """Every selector against random at equal budgets on your task: runs, table, figure.

    Parameters
    ----------
    env : ShivEnv, or a callable ``seed -> ShivEnv``
        The task. A factory (e.g. the env's class, whose first parameter is ``trial_seed``)
        gets each run's seed: what a seed varies (a layout, a start pose). An environment is
        copied for each run, so every seed runs its one trial (episodes still start from
        seeds derived from the run's).
    policy : unfitted scikit-learn estimator
        The policy class, cloned for every run: a classifier for ``control_type ==
        "discrete"``, a regressor for continuous controls.
    selectors : dict of name -> selector, list of ``method=`` names, or None
        None: every selector that fits the policy's kind and can rank states, as
        ``shiv-run -m sweep=budget`` runs them (:func:`shiv.app.methods.budget_methods`).
        Names (``["shiv", "novelty"]``) are built as ``method=<name>`` builds them, with
        ``sigma``, ``sigma_r`` and ``eps`` as the domain's. Objects (``{"shiv": SHIV(sigma=3,
        sigma_r=1)}``) are cloned for every run, with a kernel engine of the run's own and a
        ``random_state`` derived from the run's seed. Random, the reference, is always added
        (a ``"random"`` entry is replaced by it); names such as ``shiv`` and ``novelty`` get
        the reproduction's labels and colours.
    horizon : int
        Steps per roll-out (an episode may end earlier).
    budgets : share or shares in (0, 1], default (0.05, 0.15, 0.4)
        Each online iteration asks the round(b x T) highest-scoring of its T roll-out states
        (``OnlineLearner(budget=b)``), and random a random share b.
    budget_labels : int or ints >= 1
        Instead of ``budgets``: each online iteration asks exactly min(n, T) states
        (``OnlineLearner(budget_labels=n)``), random too: equal labels where episodes end
        early, as a share does not give.
    seeds : ints, default 0-9
        The runs' seeds (paired: every selector and budget runs on each).
    iterations, demonstrations, demo_horizon : int
        Online iterations after the D0 policy; D0's demonstrations and their length
        (default: ``horizon``).
    eval_episodes, eval_horizon : int
        Evaluation episodes scoring each policy (>= 1; their mean cost is the cost every
        measure uses) and their length (default: ``horizon``).
    supervisor_episodes : int
        Roll-outs of the supervisor giving ``supervisor_cost`` (the log's reference).
    audit : bool
        Label every roll-out state for the record (results.csv's ``audit_*`` columns).
    sigma, sigma_r, eps
        Only for selectors given by name: their bandwidths on standardised features and
        SHIV's eps. Default sigma: sqrt(d / 2) for d features, scikit-learn's ``gamma="scale"``
        on standardised features (gamma = 1 / d); sigma_r: sigma. No paper value exists for
        your task: choose them there (:func:`shiv.tuning.tune_bandwidths`).
    name : str
        The task's name in the table, the figure and the files (default: the env's class).
    n_jobs : int
        Runs in parallel (joblib; -1: one per core). Results do not depend on it.
    progress : bool
        A progress bar over the runs (shown only on a terminal).
    n_boot : int
        Bootstrap resamples of each interval.

    Returns
    -------
    Comparison
        ``runs`` (results.csv's columns), ``table``, ``figure``, the figure's CSVs, and
        ``to_csv(directory)``; ``print(result)`` shows the table.
    """
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    seeds = [check_int(s, "seeds", low=0) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds: give distinct seeds (at least one), got {seeds}")
    horizon = check_int(horizon, "horizon", low=1)
    shares, counts = _budgets(budgets, budget_labels)
    first = _make_env(env, seeds[0])
    check_policy_fits_controls(policy, first)
    kind = "classifier" if is_classifier(policy) else "regressor"
    given_sigma = sigma is not None
    if sigma is None:
        sigma = math.sqrt(first.feature_dim / 2)
    sigma_r = sigma if sigma_r is None else sigma_r
    specs = _specs(selectors, kind, sigma, sigma_r, eps)
    if not given_sigma and any("sigma" in (spec.method or {}) for spec in specs.values()):
        log.info(
            "compare: sigma = sqrt(d / 2) = %.3g for the %d features (scikit-learn's gamma='scale' "
            "on standardised features), sigma_r = %.3g; give yours with sigma=, sigma_r=",
            sigma,
            first.feature_dim,
            sigma_r,
        )
    _check_specs(specs, first, seeds[0], labels=counts is not None)
    setup = _Setup(
        env=env,
        policy=policy,
        specs=specs,
        name=name or type(first).__name__,
        iterations=check_int(iterations, "iterations", low=1),
        horizon=horizon,
        demonstrations=check_int(demonstrations, "demonstrations", low=1),
        demo_horizon=check_int(demo_horizon or horizon, "demo_horizon", low=1),
        eval_episodes=check_int(eval_episodes, "eval_episodes", low=1),
        eval_horizon=None
        if eval_horizon is None
        else check_int(eval_horizon, "eval_horizon", low=1),
        supervisor_episodes=check_int(supervisor_episodes, "supervisor_episodes", low=1),
        audit=bool(audit),
    )
    first.close()
    levels = counts if counts is not None else shares
    jobs = [
        _Job(
            selector,
            seed,
            None if counts is not None else float(level),
            int(level) if counts is not None else None,
        )
        for selector in ordered(specs)
        for level in levels
        for seed in seeds
    ]
    log.info(
        "compare %s: %d selectors and random at %d budgets on %d seeds: %d runs",
        setup.name,
        len(specs) - 1,
        len(levels),
        len(seeds),
        len(jobs),
    )
    bar = tqdm(total=len(jobs), desc=f"compare {setup.name}", disable=None if progress else True)
    rows: list[dict[str, Any]] = []
    try:
        runs = Parallel(n_jobs=n_jobs, return_as="generator")(
            delayed(_run)(setup, job) for job in jobs
        )
        for run_rows in runs:
            rows.extend(run_rows)
            bar.update()
    finally:
        bar.close()
    return _aggregate(pd.DataFrame(rows), setup, levels, counts is not None, n_boot)


def _aggregate(
    frame: pd.DataFrame, setup: _Setup, levels: list[float], labels_mode: bool, n_boot: int
) -> Comparison:
    """The equal-budget artifact's aggregation of the runs, and the table."""
    artifact = f"budget_{setup.name}"
    runs = frame.copy()
    if labels_mode:
        runs["budget"] = runs["budget_labels"].astype(float)
    data = with_budget_performance(runs)
    curves = budget_curves(data, artifact, n_boot)
    points = budget_points(data, artifact, n_boot)
    versus = against_random(data, setup.name, n_boot=n_boot)
    base = data[data["iteration"] == 0].groupby("seed")["cost"].mean()
    c_base = float(base.mean())
    c_sup = float(data.groupby("seed")["supervisor_cost"].first().mean())
    normalisable = can_normalise(c_base, c_sup)
    budgets = [float(b) for b in levels]
    table = _table(frame, points, versus, budgets, labels_mode, normalisable)
    return Comparison(
        runs=frame,
        table=table,
        curves=curves,
        points=points,
        versus=versus,
        name=setup.name,
        budget_axis="labels" if labels_mode else "share",
        normalisable=normalisable,
        c_base=c_base,
        c_sup=c_sup,
        sizes={
            "iterations": setup.iterations,
            "horizon": setup.horizon,
            "demonstrations": setup.demonstrations,
        },
    )


__all__ = ["Comparison", "compare"]
