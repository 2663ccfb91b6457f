"""A reproduction's runs as one dependency graph of jobs, from its stage plans.

Every job of every planned sweep (:mod:`shiv.experiments.pipeline.plan`) is a :class:`Job`:
the stage's overrides plus the job's sweeper parameters, composed as ``shiv-run -m`` would
compose them. A job waits only for what it reads:

- a random control's job waits for the SHIV job of its own seed in the sweep (or ablation)
  it is matched to, whose query counts it copies (``method.match_dir``);
- a run that tunes its bandwidths (``method.sigma=auto``: the sigma procedure) waits for
  the grid points of its search, each a job of its own (:data:`GRID`), whose rows the run
  then reads from the tuning cache.

Nothing else waits: no stage waits for another, and an artifact is aggregated as soon as
its own jobs are done (the driver's business, :mod:`shiv.experiments.pipeline.driver`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from shiv.experiments.pipeline.plan import SweepPlan

#: A job's kinds: a run of a stage (its stage's kind: ``main``, ``random``, ``ablation``,
#: ``ablation_random``), or one grid point of a bandwidth search.
GRID = "grid"


@dataclass(frozen=True)
class Job:
    """One unit of work: a run (or a grid point) and what it waits for."""

    id: str
    stage: str
    artifact: str
    kind: str
    #: The stage's sweep directory (its runs' directories lie below it).
    sweep_dir: str
    #: The stage's overrides, as its ``shiv-run -m`` call gave them.
    overrides: tuple[str, ...]
    #: The job's sweeper parameters (``{"method": "shiv", "seed": "3"}``).
    params: Mapping[str, str]
    #: The ids of the jobs it waits for.
    after: tuple[str, ...] = ()
    #: A grid job's bandwidths (sigma, sigma_r); () for a run.
    point: tuple[float, ...] = ()
    #: The ablation of an ablation stage's job ('' otherwise).
    ablation: str = ""
    #: Its stage's group ('': a paper sweep; ``ablation:<name>``; ``confirmation:<key>``).
    group: str = ""

    @property
    def is_grid(self) -> bool:
        return self.kind == GRID


@dataclass
class Graph:
    """The jobs in plan order, and each job's dependents."""

    jobs: list[Job]
    dependents: dict[str, list[str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ids = {job.id for job in self.jobs}
        for job in self.jobs:
            for before in job.after:
                if before not in ids:
                    raise ValueError(f"job {job.id} waits for {before}, which is not planned")
                self.dependents.setdefault(before, []).append(job.id)

    @property
    def by_id(self) -> dict[str, Job]:
        return {job.id: job for job in self.jobs}

    def of_artifact(self, artifact: str) -> list[Job]:
        return [job for job in self.jobs if job.artifact == artifact]


def job_id(plan: SweepPlan, params: Mapping[str, str]) -> str:
    """A job's id: its stage and parameters, e.g. ``fig3_driving+random:method=random,seed=3``."""
    return f"{plan.name}:" + ",".join(f"{k}={v}" for k, v in params.items())


#: The stage kind a random control's kind is matched to.
MATCHED_KIND = {
    "random": "main",
    "ablation_random": "ablation",
    "confirmation_random": "confirmation",
}


def _matched(plan: SweepPlan, plans: Sequence[SweepPlan]) -> SweepPlan:
    """The stage whose SHIV runs a random control stage is matched to: of the same artifact
    and group, of the kind it matches."""
    want = MATCHED_KIND[plan.kind]
    for other in plans:
        if other.kind == want and other.artifact == plan.artifact and other.group == plan.group:
            return other
    raise ValueError(f"stage {plan.name} has no stage whose SHIV runs it matches")


def _shiv_job(matched: SweepPlan, seed: str) -> str:
    """The id of ``matched``'s SHIV job of ``seed``."""
    for params in matched.jobs:
        if params.get("seed") == seed and params.get("method", "shiv") == "shiv":
            return job_id(matched, params)
    raise ValueError(f"stage {matched.name} has no SHIV run of seed {seed} to match")


def build_graph(
    plans: Sequence[SweepPlan], grid_points: Mapping[str, Sequence[tuple[float, float]]]
) -> Graph:
    """Every job of ``plans`` with its dependencies.

    ``grid_points`` maps a stage that tunes its bandwidths to the grid of its search (per
    job id of that stage: the (sigma, sigma_r) pairs); each pair becomes a grid job that the
    run waits for.
    """
    jobs: list[Job] = []
    for plan in plans:
        matched = _matched(plan, plans) if plan.kind in MATCHED_KIND else None
        for params in plan.jobs:
            jid = job_id(plan, params)
            after: list[str] = []
            if matched is not None:
                after.append(_shiv_job(matched, params["seed"]))
            for sigma, sigma_r in grid_points.get(jid, ()):
                point_id = f"{jid}:grid:sigma={sigma:g},sigma_r={sigma_r:g}"
                jobs.append(
                    Job(
                        point_id,
                        plan.name,
                        plan.artifact,
                        GRID,
                        str(plan.sweep_dir),
                        tuple(plan.overrides),
                        dict(params),
                        point=(float(sigma), float(sigma_r)),
                        ablation=plan.ablation,
                        group=plan.group,
                    )
                )
                after.append(point_id)
            jobs.append(
                Job(
                    jid,
                    plan.name,
                    plan.artifact,
                    plan.kind,
                    str(plan.sweep_dir),
                    tuple(plan.overrides),
                    dict(params),
                    tuple(after),
                    ablation=plan.ablation,
                    group=plan.group,
                )
            )
    return Graph(jobs)
