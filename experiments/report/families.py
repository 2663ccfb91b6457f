"""The families of comparisons with random, and their simultaneous (family-wise) intervals.

The Findings compare many selectors with random at once; at 95 % per comparison, a couple of
"beats random" are expected by chance alone in a family of twenty. So every comparison with
random belongs to a family, and a verdict ("beats random", "random beats") rests on the
family's simultaneous 95 % interval (:func:`shiv.experiments.measures.simultaneous_intervals`):
all of a family's intervals cover their true differences at once in 95 % of experiments. Per
domain, two families:

- ``<domain>_equal_budget``: every selector x budget of the equal-budget sweep against random
  at the same budget (``<domain>_budget_<b>_<selector>_minus_random``), from
  ``budget_<domain>_per_seed.csv``;
- ``<domain>_matched_control``: SHIV against the random control matched to its queries, at
  SHIV's own budget (``<domain>_shiv_minus_random``, from ``<fig>_random_per_seed.csv``) and
  under each ablation reading of the domain (``ablation_<name>_shiv_minus_random``, the
  ``ablation`` rows of ``ablations_per_seed.csv``).

Each family draws its resamples from a generator of its own (:func:`family_rng`), so its
intervals are the same whenever its per-seed files are. Everything here is read from the
files the artifacts and the ablation table wrote beside ``summary.csv``, so a report can be
re-aggregated without the runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from shiv.experiments.artifacts.equal_budget import quantity_name
from shiv.experiments.measures import (
    N_BOOT,
    PAIRED_COLUMNS,
    bootstrap_rng,
    largest_open,
    simultaneous_intervals,
)
from shiv.experiments.registry import ARTIFACTS, BY_NAME

#: The ablation table's per-seed file, beside ``ablations.csv``.
ABLATIONS_PER_SEED = "ablations_per_seed.csv"
#: The two kinds of family, by the suffix of their names.
EQUAL_BUDGET = "equal_budget"
MATCHED_CONTROL = "matched_control"
#: How the report names each kind of family.
FAMILY_TITLES = {
    EQUAL_BUDGET: "every selector x budget against random at the same budget",
    MATCHED_CONTROL: (
        "SHIV against its matched random control, at SHIV's own budget and under each "
        "ablation reading"
    ),
}
#: One row per comparison: which family, what is compared, and the family's intervals.
COLUMNS = [
    "family",
    "domain",
    "kind",
    "comparison",
    "selector",
    "budget",
    "ablation",
    "estimate",
    "se",
    "n_seeds",
    "boot_defined",
    "in_family",
    "family_size",
    "n_comparisons",
    "critical",
    "family_ci_low",
    "family_ci_high",
    "family_largest_open",
]


def family_rng(family: str) -> np.random.Generator:
    """The generator of ``family``'s resamples (a stream of its own)."""
    return bootstrap_rng(f"family:{family}")


def _read(path: Path) -> pd.DataFrame | None:
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError):
        return None
    return frame if len(frame) and set(PAIRED_COLUMNS) <= set(frame.columns) else None


def family_members(out_dir: str | Path) -> dict[str, dict[str, tuple[dict, pd.DataFrame]]]:
    """Family name -> comparison name -> (what it compares, its per-seed table), from the
    per-seed files in ``out_dir`` (a family whose files are missing is absent)."""
    out = Path(out_dir)
    families: dict[str, dict[str, tuple[dict, pd.DataFrame]]] = {}
    for entry in ARTIFACTS:
        if entry.kind == "equal_budget":
            table = _read(out / f"{entry.name}_per_seed.csv")
            if table is None:
                continue
            members = families.setdefault(f"{entry.prefix}_{EQUAL_BUDGET}", {})
            for (selector, budget), rows in table.groupby(["selector", "budget"], sort=False):
                name = quantity_name(entry.prefix, float(budget), str(selector))
                what = {"selector": str(selector), "budget": float(budget), "ablation": ""}
                members[name] = (what, rows.reset_index(drop=True))
        elif entry.kind == "learning_curve":
            table = _read(out / f"{entry.name}_random_per_seed.csv")
            if table is None:
                continue
            members = families.setdefault(f"{entry.prefix}_{MATCHED_CONTROL}", {})
            what = {"selector": "shiv", "budget": float("nan"), "ablation": ""}
            members[f"{entry.prefix}_shiv_minus_random"] = (what, table)
    ablations = _read(out / ABLATIONS_PER_SEED)
    if ablations is not None:
        ablations = ablations[ablations["variant"] == "ablation"]
        for (ablation, artifact), rows in ablations.groupby(["ablation", "artifact"], sort=False):
            if artifact not in BY_NAME:
                continue
            family = f"{BY_NAME[artifact].prefix}_{MATCHED_CONTROL}"
            what = {"selector": "shiv", "budget": float("nan"), "ablation": str(ablation)}
            members = families.setdefault(family, {})
            members[f"ablation_{ablation}_shiv_minus_random"] = (what, rows.reset_index(drop=True))
    return families


def comparison_families(out_dir: str | Path, n_boot: int = N_BOOT) -> pd.DataFrame:
    """Every comparison of every family found in ``out_dir`` (:data:`COLUMNS`), with its
    family's simultaneous 95 % interval (NaN where the comparison is not in its family: no
    estimate, or undefined on too many resamples; see
    :func:`~shiv.experiments.measures.simultaneous_intervals`)."""
    rows = []
    for family, members in family_members(out_dir).items():
        domain, kind = family.split("_", 1)
        tables = {name: table for name, (_, table) in members.items()}
        intervals = simultaneous_intervals(tables, family_rng(family), n_boot).set_index(
            "comparison"
        )
        for name, (what, _) in members.items():
            r = intervals.loc[name]
            rows.append(
                {
                    "family": family,
                    "domain": domain,
                    "kind": kind,
                    "comparison": name,
                    **what,
                    **{c: r[c] for c in ("estimate", "se", "n_seeds", "boot_defined")},
                    "in_family": bool(r["in_family"]),
                    "family_size": int(r["family_size"]),
                    "n_comparisons": len(members),
                    "critical": r["critical"],
                    "family_ci_low": r["family_low"],
                    "family_ci_high": r["family_high"],
                    "family_largest_open": largest_open(r["family_low"], r["family_high"]),
                }
            )
    out = pd.DataFrame(rows, columns=COLUMNS)
    order = {d: i for i, d in enumerate(e.prefix for e in ARTIFACTS if e.kind == "learning_curve")}
    rank = out["domain"].map(lambda d: order.get(d, len(order))) * 2 + (
        out["kind"] == MATCHED_CONTROL
    )
    return (
        out.assign(_rank=rank)
        .sort_values("_rank", kind="stable")
        .drop(columns="_rank")
        .reset_index(drop=True)
    )


def families_paragraph(families: pd.DataFrame) -> str:
    """REPORT's paragraph on how each family is defined and how many comparisons it holds."""
    head = (
        "Family-wise verdicts. A comparison with random says a selector beats random, or that "
        "random beats it, only where its family's simultaneous 95 % interval excludes zero; "
        "per domain the comparisons form two families: "
        f"the equal-budget family ({FAMILY_TITLES[EQUAL_BUDGET]}) and the matched-control "
        f"family ({FAMILY_TITLES[MATCHED_CONTROL]}). Each family's intervals come from one "
        f"seed bootstrap ({N_BOOT:,} resamples of whole seeds from a generator of the family's "
        "own; every comparison of the family on the same resample, a comparison run on fewer "
        "seeds taking the first of the resample's draws that are its own): on each resample, "
        "every comparison's deviation from its estimate over its standard error on that "
        "resample (the delta method for a difference over C_base - C_sup), the largest over "
        "the family; with c that largest deviation's 95th percentile, each interval is the "
        "estimate +- c standard errors. A resample on which a comparison is undefined counts "
        "as the largest deviation, as the per-comparison intervals count it against both "
        "bounds. Every comparison's interval alone stays in the tables beside it, labelled "
        'as such, and every "no difference" says the largest difference its family-wise '
        "interval leaves open."
    )
    if families.empty:
        return (
            head + " No family-wise interval could be computed here: the artifacts hold no "
            'per-seed differences (`*_per_seed.csv`), so every verdict below is "not '
            'measured" where it would rest on one.'
        )
    parts = []
    for family, rows in families.groupby("family", sort=False):
        domain, kind = family.split("_", 1)
        n, size = len(rows), int(rows["family_size"].iloc[0])
        c = rows["critical"].iloc[0]
        what = "equal budgets" if kind == EQUAL_BUDGET else "matched control"
        crit = (
            "no interval: no comparison has one of its own"
            if size == 0
            else f"c = {c:.2f}"
            if np.isfinite(c)
            else "no interval: undefined on too many resamples"
        )
        held = f"{size} in the family" + ("" if size == n else f" ({n - size} without an interval)")
        parts.append(f"{domain}, {what}: {n} comparison{'s' if n != 1 else ''}, {held}, {crit}")
    return head + " Here: " + "; ".join(parts) + "."
