"""The study's confirmation on fresh seeds: the runs each claim needs, as stages of the queue.

After the study is aggregated, its claims (:mod:`shiv.experiments.report.claims`: every
comparison the family-wise verdicts call "beats" or "worse", and SHIV against random at its
own budget in every domain, with the readings of that comparison) are checked on evaluation
seeds disjoint from every sweep's and from the development seeds: :data:`FRESH_SEEDS`. Each
claim's runs (:func:`~shiv.experiments.report.claims.confirmation_plan`) become stages:

- an equal-budget claim: its selector and random at the claim's budget, in the claim's
  budget sweep's configuration, below ``confirmation/<artifact>`` (a random run at a budget
  serves every claim of that sweep at that budget: it is one job);
- a claim at SHIV's own budget: SHIV, then a random control matched to it seed by seed,
  under the claim's reading's overrides, below ``confirmation/<artifact>[-<reading>]``.

Their results are compared as the study compared them (:func:`confirmation_frames`, then
:func:`~shiv.experiments.report.claims.confirmation_results`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from shiv.experiments.io import load_results
from shiv.experiments.pipeline.plan import QUICK_SEEDS, SweepPlan, plan_sweep
from shiv.experiments.registry import compose_sweep

#: The first fresh seed of each domain's confirmation: every sweep's seeds are below 1,050
#: (Fig. 3-5, Table I and the budget curves from 0, Fig. 6 from 1,000) and development seeds
#: are 5,000-5,999, so 2,000 on is fresh for every domain.
FRESH_SEEDS: Mapping[str, int] = {"driving": 2000, "grasping": 2000, "needle": 2000}


def fresh_seeds(n_seeds: Mapping[str, int], scale: str) -> dict[str, list[int]]:
    """Per domain, its fresh seeds: ``n_seeds[domain]`` of them from :data:`FRESH_SEEDS` at
    paper scale, :data:`QUICK_SEEDS` at quick scale."""
    return {
        domain: list(range(first, first + (n_seeds[domain] if scale == "paper" else QUICK_SEEDS)))
        for domain, first in FRESH_SEEDS.items()
    }


def _group(entry: Mapping[str, object]) -> str:
    """Where a claim's runs live: its sweep, and for a reading, the reading."""
    ablation = str(entry.get("ablation") or "")
    return str(entry["artifact"]) + (f"-{ablation}" if ablation else "")


def confirmation_stages(
    plan: Sequence[Mapping[str, object]],
    claims: pd.DataFrame,
    scale: str,
    root: Path,
    extra: list[str],
) -> list[SweepPlan]:
    """The stages that run ``plan``'s fresh runs (one job per distinct run), in plan order."""
    ablation_of = dict(zip(claims["claim"], claims["ablation"].fillna("").astype(str), strict=True))
    stages: dict[tuple, SweepPlan] = {}
    for entry in plan:
        entry = {**entry, "ablation": ablation_of.get(str(entry["claim"]), "")}
        artifact = str(entry["artifact"])
        group = _group(entry)
        swept = set(compose_sweep(artifact).params)
        seeds = ",".join(str(s) for s in entry["seeds"])  # type: ignore[union-attr]
        for run in entry["runs"]:  # type: ignore[union-attr]
            method = str(run["method"])
            params = {"seed": seeds}
            more = []
            for override in run["overrides"]:
                key, _, value = str(override).partition("=")
                if key in swept:
                    params[key] = value
                else:
                    more.append(str(override))
            matched = run.get("matched_to")
            kind = "confirmation_random" if matched else "confirmation"
            key = (group, method, tuple(sorted(params.items())), tuple(more), kind)
            if key in stages:
                continue
            if matched:
                shiv_dir = root / scale / "confirmation" / group / str(matched)
                more.append(f"method.match_dir={shiv_dir.resolve()}")
            stage = plan_sweep(
                artifact,
                scale,
                root,
                None,
                extra,
                methods=(method,),
                more=tuple(more),
                directory=f"confirmation/{group}",
                set_params=params,
            )
            budget = params.get("method.budget")
            stage.name = f"confirmation:{group}:{method}" + (f"@{budget}" if budget else "")
            stage.kind, stage.group = kind, f"confirmation:{group}"
            stages[key] = stage
    return list(stages.values())


def confirmation_frames(
    plan: Sequence[Mapping[str, object]], claims: pd.DataFrame, root: Path, scale: str
) -> dict[str, pd.DataFrame]:
    """Per claim of ``plan``, the finished fresh runs of its group (the study's measure reads
    only the claim's selector and random at its budget); a claim without runs is absent."""
    ablation_of = dict(zip(claims["claim"], claims["ablation"].fillna("").astype(str), strict=True))
    frames: dict[str, pd.DataFrame] = {}
    for entry in plan:
        entry = {**entry, "ablation": ablation_of.get(str(entry["claim"]), "")}
        directory = root / scale / "confirmation" / _group(entry)
        try:
            frames[str(entry["claim"])] = load_results(directory, skip_unfinished=True)
        except (FileNotFoundError, ValueError):
            continue
    return frames
