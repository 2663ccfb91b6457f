"""What a reproduction launches: one :class:`SweepPlan` per stage, in launch order.

Each paper sweep (``conf/sweep/<artifact>.yaml``, for every artifact of
:mod:`shiv.experiments.registry`, in its order) is one ``shiv-run -m`` multirun; after each
learning-curve sweep (Fig. 3, 4, 5) comes its random control, the same sweep with
``method=random`` and ``method.match_dir`` pointing at the sweep's SHIV runs, so that on
every seed it asks as many states as SHIV at every iteration (its runs land beside the
others, in ``random/seed<N>``); then the ablations of :mod:`shiv.experiments.report.ablations`,
each into its own directory ``<out>/sweeps/<scale>/ablations/<name>``, an ablation of a
learning curve followed by its own random control matched to the ablation's SHIV runs.

Every sweep writes to a fixed directory with job subdirectories named after the swept
values, so that re-running the same plan finds its finished runs; runs of another scale or
seed count go to another directory, so they are never mixed into an aggregate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import RangeSweep

from shiv.experiments.artifacts import kind_of
from shiv.experiments.registry import compose_sweep, expand, jobs
from shiv.experiments.report.ablations import ABLATIONS, Ablation

SCALES = ("paper", "quick")

#: Seeds (tracks, trials, start poses) per sweep at quick scale; paper scale uses the sweep's.
QUICK_SEEDS = 3


@dataclass
class SweepPlan:
    """One sweep to launch: where it writes and the ``shiv-run -m`` overrides that say how."""

    name: str
    sweep_dir: Path
    n_runs: int
    overrides: list[str] = field(default_factory=list)
    #: The paper sweep it runs or modifies (``name`` is the stage: ``<artifact>``,
    #: ``<artifact>+random``, ``ablation:<name>`` or ``ablation:<name>+random``).
    artifact: str = ""
    #: ``main``, ``random``, ``ablation`` or ``ablation_random``.
    kind: str = "main"
    #: The ablation an ``ablation`` or ``ablation_random`` stage belongs to.
    ablation: str = ""
    #: What a random control stage is matched within: the stage of the same artifact and
    #: group whose SHIV runs it matches (``""``: the paper sweeps; ``ablation:<name>``;
    #: ``confirmation:<key>``).
    group: str = ""
    #: The sweeper's parameters of every job (e.g. ``{"method": "shiv", "seed": "2"}``).
    jobs: list[dict[str, str]] = field(default_factory=list)


def first_seeds(value: str, n_seeds: int) -> str:
    """The first ``n_seeds`` of a sweep's seed parameter: ``range(a,a+n)`` for a range of
    step 1, else the comma list of its first values."""
    (override,) = OverridesParser.create().parse_overrides([f"seed={value}"])
    sweep = override.value()
    if isinstance(sweep, RangeSweep) and sweep.step == 1:
        return f"range({int(sweep.start)},{int(sweep.start) + n_seeds})"
    return ",".join(expand("seed", value)[:n_seeds])


def plan_sweep(
    name: str,
    scale: str,
    root: Path,
    seeds: int | None,
    extra: list[str],
    *,
    methods: tuple[str, ...] | None = None,
    more: tuple[str, ...] = (),
    directory: str | None = None,
    n_seeds: int | None = None,
    set_params: dict[str, str] | None = None,
) -> SweepPlan:
    """The launch of sweep ``name`` at ``scale`` below ``root``.

    ``seeds`` (default: the sweep's seeds at paper scale, :data:`QUICK_SEEDS` at quick
    scale) replaces the sweep's seed range by its first ``seeds`` values; a seed count other
    than the scale's default gets its own directory so aggregates never mix seed sets.
    ``methods`` replaces the sweep's method list, ``more`` adds overrides to every job,
    ``directory`` (default ``name``) is the sweep's directory below ``root/<scale label>``,
    and ``n_seeds`` (at most the run's seed count) runs only the first ``n_seeds`` seeds.
    ``set_params`` sets sweeper parameters last (e.g. ``{"seed": "2000,2001"}`` for seeds of
    one's own, ``{"method.budget": "0.15"}`` for one budget of a budget sweep).
    """
    spec = compose_sweep(name)
    params = dict(spec.params)
    sweep_seeds = len(expand("seed", params["seed"]))
    default_seeds = sweep_seeds if scale == "paper" else QUICK_SEEDS
    run_seeds = default_seeds if seeds is None else seeds
    if run_seeds < 1:
        raise ValueError(f"seeds={run_seeds} is not allowed: at least one seed per sweep")
    label = scale if run_seeds == default_seeds else f"{scale}-{run_seeds}seeds"
    if n_seeds is not None and n_seeds < run_seeds:
        run_seeds = n_seeds
    sweep_dir = (root / label / (directory or name)).resolve()
    overrides = [
        f"sweep={name}",
        f"scale={scale}",
        f"hydra.sweep.dir={sweep_dir}",
    ]
    if spec.subdir is not None:
        overrides.append(f"hydra.sweep.subdir={spec.subdir}")
    if run_seeds != sweep_seeds:
        params["seed"] = first_seeds(params["seed"], run_seeds)
        overrides.append(f"hydra.sweeper.params.seed='{params['seed']}'")
    if methods is not None:
        params["method"] = ",".join(methods)
        overrides.append(f"hydra.sweeper.params.method='{params['method']}'")
        if len(methods) == 1:
            # The primary config too, so that method-specific overrides (e.g. the random
            # control's method.match_dir) apply to a config that has them.
            overrides.append(f"method={methods[0]}")
    for key, value in (set_params or {}).items():
        params[key] = str(value)
        overrides.append(f"hydra.sweeper.params.{key}='{value}'")
    if spec.aggregates:
        overrides.append("~hydra.callbacks.aggregate")
    job_list = jobs(params)
    return SweepPlan(
        name, sweep_dir, len(job_list), [*overrides, *more, *extra], artifact=name, jobs=job_list
    )


def plan_random_control(
    main: SweepPlan, scale: str, root: Path, seeds: int | None, extra: list[str]
) -> SweepPlan:
    """The random control of a learning-curve sweep: the same sweep directory and seeds,
    ``method=random`` matched per iteration to the sweep's SHIV runs of the same seed."""
    plan = plan_sweep(
        main.artifact,
        scale,
        root,
        seeds,
        extra,
        methods=("random",),
        more=(f"method.match_dir={main.sweep_dir / 'shiv'}",),
    )
    plan.name, plan.kind = f"{main.artifact}+random", "random"
    return plan


def ablation_seeds(ablation: Ablation, scale: str, seeds: int | None) -> int | None:
    """How many of the run's seeds an ablation uses: its ``paper_seeds`` at paper scale
    (unless ``--seeds`` says otherwise), else all (None)."""
    return ablation.paper_seeds if scale == "paper" and seeds is None else None


def ablation_directory(ablation: Ablation, n_seeds: int | None) -> str:
    """``ablations/<name>``, or ``ablations/<name>-<n>seeds`` when it runs fewer seeds."""
    return ablation.directory + (f"-{n_seeds}seeds" if n_seeds else "")


def plan_ablation(
    ablation: Ablation, scale: str, root: Path, seeds: int | None, extra: list[str]
) -> SweepPlan:
    """An ablation's sweep: its artifact's sweep with the ablation's methods and overrides,
    into ``ablations/<name>`` (``ablations/<name>-<n>seeds`` when it runs fewer seeds)."""
    n_seeds = ablation_seeds(ablation, scale, seeds)
    methods = ablation.methods if "method" in compose_sweep(ablation.artifact).params else None
    plan = plan_sweep(
        ablation.artifact,
        scale,
        root,
        seeds,
        extra,
        methods=methods,
        more=ablation.overrides,
        directory=ablation_directory(ablation, n_seeds),
        n_seeds=n_seeds,
    )
    plan.name, plan.kind, plan.ablation = f"ablation:{ablation.name}", "ablation", ablation.name
    plan.group = plan.name
    return plan


def plan_ablation_random_control(
    ablation_plan: SweepPlan,
    ablation: Ablation,
    scale: str,
    root: Path,
    seeds: int | None,
    extra: list[str],
) -> SweepPlan:
    """The random control of ``ablation`` (planned as ``ablation_plan``): the ablation's
    directory and seeds, ``method=random`` matched per iteration to the ablation's SHIV runs
    of the same seed, under the ablation's overrides other than SHIV's own
    (:attr:`~shiv.experiments.ablations.Ablation.control_overrides`)."""
    n_seeds = ablation_seeds(ablation, scale, seeds)
    sweep_dir = ablation_plan.sweep_dir
    plan = plan_sweep(
        ablation.artifact,
        scale,
        root,
        seeds,
        extra,
        methods=("random",),
        more=(*ablation.control_overrides, f"method.match_dir={sweep_dir / 'shiv'}"),
        directory=ablation_directory(ablation, n_seeds),
        n_seeds=n_seeds,
    )
    plan.name, plan.kind = f"ablation:{ablation.name}+random", "ablation_random"
    plan.ablation = ablation.name
    plan.group = f"ablation:{ablation.name}"
    return plan


def plan_all(
    names: list[str],
    scale: str,
    root: Path,
    seeds: int | None,
    extra: list[str],
    ablations: bool | str = True,
) -> list[SweepPlan]:
    """Every stage of a reproduction of ``names`` (and, with ``ablations``, the ablations of
    those artifacts with their random controls; ``"paper"``: only those the paper's scope
    runs), in plan order."""
    plans = []
    for name in names:
        main = plan_sweep(name, scale, root, seeds, extra)
        plans.append(main)
        if kind_of(name).random_control:
            plans.append(plan_random_control(main, scale, root, seeds, extra))
    if ablations:
        for a in ABLATIONS:
            if a.artifact not in names or (ablations == "paper" and not a.in_paper_scope):
                continue
            plan = plan_ablation(a, scale, root, seeds, extra)
            plans.append(plan)
            if a.has_random_control:
                plans.append(plan_ablation_random_control(plan, a, scale, root, seeds, extra))
    return plans
