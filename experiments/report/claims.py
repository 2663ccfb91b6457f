"""The study's claims, what it takes to check them on fresh seeds, and whether they held.

A *claim* is a comparison with random whose family-wise verdict
(:mod:`shiv.experiments.report.families`) says "beats" or "worse", plus, in every domain and
whatever its verdict, SHIV against its matched random control at SHIV's own budget (the
paper's own comparison). :func:`claims` lists them from ``summary.csv`` and ``ablations.csv``
(one row each, :data:`COLUMNS`; ``claims.csv``). :func:`confirmation_plan` says what must be
run on fresh evaluation seeds to check each, :func:`confirmation_results` computes the fresh
comparisons from those runs, and :func:`held_on_fresh_seeds` says per claim whether it held.
All four take and return plain frames, dicts and paths: how the runs are launched, and which
fresh seeds they use, is the caller's.

The rule for "held" (:func:`held`): the fresh comparison's own 95 % interval (each claim is one
comparison fixed before the fresh runs, so no family is formed there) must say what the claim
says: for "beats", a lower bound above zero; for "worse", an upper bound below zero; for "no
difference larger than B either way", an interval that includes zero and an estimate within
+-B. A claim not measured has nothing to check.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shiv.atomic import write_csv_atomic
from shiv.experiments.artifacts.equal_budget import with_budget_performance
from shiv.experiments.artifacts.style import label
from shiv.experiments.io import load_results
from shiv.experiments.measures import (
    N_BOOT,
    bootstrap_rng,
    largest_open,
    random_control_difference,
)
from shiv.experiments.numbers import DIFFERENCE, NOT_MEASURED, fmt, no_difference
from shiv.experiments.registry import ARTIFACTS, BY_NAME
from shiv.experiments.report.ablations import BY_NAME as ABLATIONS_BY_NAME
from shiv.params import is_finite_number

#: ``claims.csv`` beside ``summary.csv``; the fresh comparisons, when they have run, in
#: ``confirmation.csv`` (:func:`write_confirmation`).
CLAIMS_FILE = "claims.csv"
CONFIRMATION_FILE = "confirmation.csv"
#: The verdicts of a claim.
BEATS, WORSE, NO_DIFFERENCE = "beats", "worse", "no difference"
#: What a claim says before its confirmation has run, and where it has nothing to check.
NOT_RUN = "not run"
NOTHING_TO_CHECK = "nothing to check (not measured)"
#: The kinds of claim: a selector against random at an equal budget, SHIV against its matched
#: control at its own budget, and the same under an ablation reading.
KINDS = ("equal_budget", "own_budget", "ablation")
COLUMNS = [
    "claim",
    "domain",
    "kind",
    "compared",
    "selector",
    "budget",
    "ablation",
    "artifact",
    "estimate",
    "ci_low",
    "ci_high",
    "family",
    "family_size",
    "family_critical",
    "family_ci_low",
    "family_ci_high",
    "verdict",
    "largest_open",
    "statement",
    "n_seeds",
    "held",
    "fresh_estimate",
    "fresh_ci_low",
    "fresh_ci_high",
    "fresh_n_seeds",
    "fresh_statement",
]
#: The columns of ``confirmation.csv``: one fresh comparison per claim.
CONFIRMATION_COLUMNS = ["claim", "estimate", "ci_low", "ci_high", "boot_defined", "n_seeds"]
#: Fresh evaluation seeds per claim, by domain: as many as the study's equal-budget sweeps ran
#: (20 driving tracks, 20 needle starts, the paper's 8 grasping trials), so a fresh interval is
#: about as wide as the one the claim was found on (:func:`confirmation_plan` says what that
#: buys).
CONFIRMATION_SEEDS: Mapping[str, int] = {"driving": 20, "grasping": 8, "needle": 20}
#: What each domain calls a seed.
SEED_NAMES: Mapping[str, str] = {"driving": "tracks", "grasping": "trials", "needle": "starts"}


def _domains() -> list[str]:
    """The learning-curve domains, in the registry's order."""
    return [entry.prefix for entry in ARTIFACTS if entry.kind == "learning_curve"]


def _curve_artifact(domain: str) -> str:
    return next(e.name for e in ARTIFACTS if e.kind == "learning_curve" and e.prefix == domain)


def _verdict(low: object, high: object) -> str:
    if not (is_finite_number(low) and is_finite_number(high)):
        return NOT_MEASURED
    if low > 0:  # type: ignore[operator]
        return BEATS
    if high < 0:  # type: ignore[operator]
        return WORSE
    return NO_DIFFERENCE


def statement(verdict: str, name: str, low: float, high: float, where: str = "") -> str:
    """A claim in words: "One-class SVM beats random at 40 %", "random beats SHIV", "no
    difference larger than +0.120 either way", or "not measured"."""
    where = f" {where}" if where else ""
    if verdict == BEATS:
        return f"{name} beats random{where}"
    if verdict == WORSE:
        return f"random beats {name}{where}"
    if verdict == NO_DIFFERENCE:
        return no_difference(low, high, DIFFERENCE)
    return NOT_MEASURED


def _row(
    claim: str,
    domain: str,
    kind: str,
    compared: str,
    values: Mapping[str, object],
    name: str,
    where: str = "",
) -> dict[str, object]:
    low, high = values.get("family_ci_low"), values.get("family_ci_high")
    verdict = _verdict(low, high)
    if not is_finite_number(values.get("estimate")):
        verdict = NOT_MEASURED
    row: dict[str, object] = dict.fromkeys(COLUMNS, float("nan"))
    row.update({k: v for k, v in values.items() if k in COLUMNS})
    row.update(
        claim=claim,
        domain=domain,
        kind=kind,
        compared=compared,
        verdict=verdict,
        largest_open=largest_open(low, high) if verdict == NO_DIFFERENCE else float("nan"),  # type: ignore[arg-type]
        statement=statement(verdict, name, low, high, where),  # type: ignore[arg-type]
        held=NOT_RUN if verdict != NOT_MEASURED else NOTHING_TO_CHECK,
        fresh_statement="",
    )
    return row


def _percent(quantity: str) -> float:
    """The budget of ``<prefix>_budget_<b>_<selector>_minus_random``, in percent."""
    return float(quantity.split("_budget_", 1)[1].split("_", 1)[0])


def _budget_artifacts(domain: str) -> list[str]:
    """The equal-budget artifacts of ``domain``: its own, then any other reading of it (e.g.
    under another supervisor), in the registry's order."""
    return [e.name for e in ARTIFACTS if e.kind == "equal_budget" and e.domain == domain]


def _readings(ablations: pd.DataFrame | None, domain: str, always: bool) -> list[pd.Series]:
    """The ablation rows of ``domain`` whose ablation is (``always``) or is not claimed
    whatever its verdict (:attr:`~shiv.experiments.report.ablations.Ablation.always_claimed`)."""
    if ablations is None or ablations.empty or "random_family_ci_low" not in ablations:
        return []
    rows = []
    for _, a in ablations[ablations["variant"] == "ablation"].iterrows():
        artifact = str(a["artifact"])
        if artifact not in BY_NAME or BY_NAME[artifact].prefix != domain:
            continue
        ablation = ABLATIONS_BY_NAME.get(str(a["ablation"]))
        if (ablation is not None and ablation.always_claimed) == always:
            rows.append(a)
    return rows


def _always_claimed(a: pd.Series, domain: str) -> dict[str, object]:
    """The claim of a reading of SHIV's own-budget comparison (the supervisor, the stop
    rule): SHIV against its matched control under the reading, whatever its verdict."""
    ablation = ABLATIONS_BY_NAME[str(a["ablation"])]
    return _row(
        f"ablation_{a['ablation']}_shiv_minus_random",
        domain,
        "own_budget",
        f"SHIV vs random at its own budget under `{a['ablation']}` ({ablation.source})",
        {
            "estimate": a["shiv_minus_random"],
            "ci_low": a["random_ci_low"],
            "ci_high": a["random_ci_high"],
            "family": a.get("random_family", ""),
            "family_size": a.get("random_family_size"),
            "family_ci_low": a["random_family_ci_low"],
            "family_ci_high": a["random_family_ci_high"],
            "selector": "shiv",
            "artifact": str(a["artifact"]),
            "ablation": str(a["ablation"]),
            "n_seeds": a.get("random_n_seeds"),
        },
        "SHIV",
        f"under {a['ablation']}",
    )


def _summary_values(row: pd.Series | None) -> dict[str, object]:
    if row is None:
        return {}
    return {
        "estimate": row.get("ours"),
        "ci_low": row.get("ci_low"),
        "ci_high": row.get("ci_high"),
        "family": row.get("family") if isinstance(row.get("family"), str) else "",
        "family_size": row.get("family_size"),
        "family_ci_low": row.get("family_ci_low"),
        "family_ci_high": row.get("family_ci_high"),
    }


def claims(
    summary: pd.DataFrame,
    ablations: pd.DataFrame | None = None,
    families: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """The study's claims, one row each (:data:`COLUMNS`), per domain in the registry's order:
    SHIV against its matched random control at its own budget (always, whatever its verdict:
    "not measured" where it has no family-wise interval), then every equal-budget comparison
    and every ablation reading whose family-wise interval excludes zero.

    ``summary`` and ``ablations`` are ``summary.csv`` and ``ablations.csv`` with their
    family-wise columns (:func:`shiv.experiments.report.summary.with_families`,
    :func:`shiv.experiments.report.ablations.with_families`); ``families``
    (:func:`shiv.experiments.report.families.comparison_families`), where given, adds each
    claim's seeds and its family's critical value. ``held`` is "not run" until
    :func:`held_on_fresh_seeds` fills it.
    """
    by_quantity = {str(r["quantity"]): r for _, r in summary.iterrows()}
    extra = (
        families.set_index("comparison")[["n_seeds", "critical"]]
        if families is not None and len(families)
        else None
    )
    rows: list[dict[str, object]] = []
    for domain in _domains():
        own = f"{domain}_shiv_minus_random"
        rows.append(
            _row(
                own,
                domain,
                "own_budget",
                "SHIV vs random asking as many states at every iteration (SHIV's own budget)",
                {
                    **_summary_values(by_quantity.get(own)),
                    "selector": "shiv",
                    "artifact": _curve_artifact(domain),
                    "ablation": "",
                },
                "SHIV",
                "at its own budget",
            )
        )
        rows += [_always_claimed(a, domain) for a in _readings(ablations, domain, True)]
        for budget_artifact in _budget_artifacts(domain):
            prefix = BY_NAME[budget_artifact].prefix
            where = (
                ""
                if prefix == domain
                else f" ({BY_NAME[budget_artifact].title.split(': ', 1)[-1]})"
            )
            budget_rows = [
                r
                for q, r in by_quantity.items()
                if q.startswith(f"{prefix}_budget_") and q.endswith("_minus_random")
            ]
            budget_rows.sort(key=lambda r: _percent(str(r["quantity"])))
            for r in budget_rows:
                q = str(r["quantity"])
                values = _summary_values(r)
                if not is_finite_number(values["estimate"]):
                    continue
                verdict = _verdict(values["family_ci_low"], values["family_ci_high"])
                if verdict not in (BEATS, WORSE):
                    continue
                tail = q.split("_budget_", 1)[1].removesuffix("_minus_random")
                percent, selector = tail.split("_", 1)
                rows.append(
                    _row(
                        q,
                        domain,
                        "equal_budget",
                        f"{label(selector)} vs random at {percent} % of each roll-out{where}",
                        {
                            **values,
                            "selector": selector,
                            "budget": float(percent) / 100,
                            "artifact": budget_artifact,
                            "ablation": "",
                        },
                        label(selector),
                        f"at {percent} %",
                    )
                )
        if ablations is None or ablations.empty or "random_family_ci_low" not in ablations:
            continue
        for a in _readings(ablations, domain, False):
            artifact = str(a["artifact"])
            low, high = a["random_family_ci_low"], a["random_family_ci_high"]
            if _verdict(low, high) not in (BEATS, WORSE):
                continue
            ablation = ABLATIONS_BY_NAME.get(str(a["ablation"]))
            source = f" ({ablation.source})" if ablation is not None and ablation.source else ""
            rows.append(
                _row(
                    f"ablation_{a['ablation']}_shiv_minus_random",
                    domain,
                    "ablation",
                    f"SHIV vs its matched random control under `{a['ablation']}`{source}",
                    {
                        "estimate": a["shiv_minus_random"],
                        "ci_low": a["random_ci_low"],
                        "ci_high": a["random_ci_high"],
                        "family": a.get("random_family", ""),
                        "family_size": a.get("random_family_size"),
                        "family_ci_low": low,
                        "family_ci_high": high,
                        "selector": "shiv",
                        "artifact": artifact,
                        "ablation": str(a["ablation"]),
                        "n_seeds": a.get("random_n_seeds"),
                    },
                    "SHIV",
                    f"under {a['ablation']}",
                )
            )
    out = pd.DataFrame(rows, columns=COLUMNS)
    if extra is not None:
        for i, r in out.iterrows():
            if r["claim"] in extra.index:
                out.loc[i, "n_seeds"] = extra.loc[r["claim"], "n_seeds"]
                out.loc[i, "family_critical"] = extra.loc[r["claim"], "critical"]
    return out


# --- the confirmation on fresh seeds ------------------------------------------------------


def _power(claim: pd.Series, n_fresh: int) -> float:
    """The chance that a fresh 95 % interval on ``n_fresh`` seeds excludes zero on the claim's
    side, were the study's estimate the true difference (normal approximation; the standard
    error scales as one over the square root of the seeds)."""
    est, c = claim.get("estimate"), claim.get("family_critical")
    low, high = claim.get("family_ci_low"), claim.get("family_ci_high")
    n = claim.get("n_seeds")
    if not all(is_finite_number(x) for x in (est, c, low, high, n)) or not c or not n_fresh:
        return float("nan")
    se = (float(high) - float(low)) / (2 * float(c)) * math.sqrt(float(n) / n_fresh)
    return float(stats.norm.cdf(abs(float(est)) / se - 1.959964)) if se > 0 else 1.0


def confirmation_plan(
    claims: pd.DataFrame,
    n_seeds: Mapping[str, int] = CONFIRMATION_SEEDS,
    seeds: Mapping[str, Sequence[int]] | None = None,
) -> list[dict[str, object]]:
    """What to run on fresh evaluation seeds to check ``claims`` (:func:`claims`): one entry
    per claim that says "beats" or "worse", and SHIV against random at its own budget in
    every domain.

    Each entry: ``claim``, ``domain``, ``kind``, ``artifact`` (the sweep whose configuration
    the runs use, ``sweep=<artifact>``), ``runs`` (the two methods to run on every fresh
    seed, each ``{"method", "overrides", "matched_to"}``: Hydra overrides to add to the
    sweep's, and for a matched random control the method whose queries it matches per
    iteration, ``method.match_dir`` of that method's runs on the same seed), ``budget``,
    ``n_seeds`` and ``seeds`` (``seeds[domain]`` where given: which fresh seeds is the
    caller's choice, disjoint from the study's and from the development seeds; None
    otherwise), and ``why`` (the size and what it buys). ``n_seeds`` defaults to
    :data:`CONFIRMATION_SEEDS`: as many as the study's equal-budget sweeps, so a fresh
    interval is about as wide as the one the claim was found on; ``why`` gives the chance
    that the fresh interval excludes zero were the study's estimate the truth (less in
    truth: the winners of a family overstate their effects).
    """
    plan: list[dict[str, object]] = []
    for _, claim in claims.iterrows():
        if claim["kind"] != "own_budget" and claim["verdict"] not in (BEATS, WORSE):
            continue
        domain = str(claim["domain"])
        chosen = list(seeds[domain]) if seeds is not None and domain in seeds else None
        n = len(chosen) if chosen is not None else int(n_seeds[domain])
        if claim["kind"] == "equal_budget":
            budget = float(claim["budget"])
            at = [f"method.budget={budget:g}"]
            runs = [
                {"method": str(claim["selector"]), "overrides": at, "matched_to": None},
                {"method": "random", "overrides": at, "matched_to": None},
            ]
        else:
            budget = float("nan")
            name = claim["ablation"] if isinstance(claim["ablation"], str) else ""
            ablation = ABLATIONS_BY_NAME.get(name) if name else None
            shiv = list(ablation.overrides) if ablation is not None else []
            control = list(ablation.control_overrides) if ablation is not None else []
            runs = [
                {"method": "shiv", "overrides": shiv, "matched_to": None},
                {"method": "random", "overrides": control, "matched_to": "shiv"},
            ]
        unit = SEED_NAMES.get(domain, "seeds")
        usual = CONFIRMATION_SEEDS.get(domain)
        why = (
            f"{n} fresh {unit}, as many as the study's equal-budget sweep of the domain ran"
            if n == usual
            else f"{n} fresh {unit} (the caller's choice; the study's equal-budget sweep ran "
            f"{usual})"
        )
        power = _power(claim, n)
        if claim["verdict"] in (BEATS, WORSE) and math.isfinite(power):
            why += (
                f"; were the study's estimate ({fmt(claim['estimate'], DIFFERENCE)}) the true "
                f"difference, a fresh interval would exclude zero with probability about "
                f"{100 * power:.0f} %"
            )
        elif claim["kind"] == "own_budget":
            why += "; SHIV against random at its own budget is checked whatever its verdict"
        plan.append(
            {
                "claim": str(claim["claim"]),
                "domain": domain,
                "kind": str(claim["kind"]),
                "artifact": str(claim["artifact"]),
                "runs": runs,
                "budget": budget,
                "n_seeds": n,
                "seeds": chosen,
                "why": why,
            }
        )
    return plan


def plan_runs(plan: Sequence[Mapping[str, object]]) -> list[dict[str, object]]:
    """The distinct runs ``plan`` asks for (a random selector at a budget serves every claim
    of its domain at that budget; a matched control serves only its own SHIV's claim), each
    with the ``claims`` it serves: what the confirmation costs."""
    runs: dict[tuple, dict[str, object]] = {}
    for entry in plan:
        for run in entry["runs"]:  # type: ignore[attr-defined]
            matched = run["matched_to"]
            key = (
                entry["artifact"],
                run["method"],
                tuple(run["overrides"]),
                entry["claim"] if matched else None,
            )
            if key not in runs:
                runs[key] = {
                    "artifact": entry["artifact"],
                    "method": run["method"],
                    "overrides": list(run["overrides"]),
                    "matched_to": matched,
                    "n_seeds": entry["n_seeds"],
                    "seeds": entry["seeds"],
                    "claims": [],
                }
            runs[key]["claims"].append(entry["claim"])  # type: ignore[attr-defined]
    return list(runs.values())


def confirmation_results(
    plan: Sequence[Mapping[str, object]],
    runs: Mapping[str, pd.DataFrame | str | Path],
    n_boot: int = N_BOOT,
) -> pd.DataFrame:
    """The fresh comparison of each planned claim (:data:`CONFIRMATION_COLUMNS`), from
    ``runs[claim]``: the results of that claim's fresh runs (a tidy frame of results.csv
    rows, or a folder of finished runs to load). For a claim at an equal budget the frame may
    hold other budgets and selectors too (only the claim's selector and random at its budget
    are read); for SHIV against its matched control, only ``shiv`` and ``random`` are read.
    The same measure as the study's (paired by seed, mean over the online iterations, the
    normalisation recomputed on every resample), each interval from a generator of its own
    (``confirmation:<claim>``). A claim without runs has no row."""
    rows = []
    for entry in plan:
        claim = str(entry["claim"])
        if claim not in runs:
            continue
        frame = runs[claim]
        frame = load_results(frame) if isinstance(frame, (str, Path)) else frame
        treatment = str(entry["runs"][0]["method"])  # type: ignore[index]
        if entry["kind"] == "equal_budget":
            data = with_budget_performance(frame)
            at = data[np.isclose(data["budget"], float(entry["budget"]))]  # type: ignore[arg-type]
        else:
            at = frame
        pair = at[at["method"].isin([treatment, "random"])]
        r = random_control_difference(
            pair, treatment, "random", n_boot, bootstrap_rng(f"confirmation:{claim}")
        )
        rows.append(
            {
                "claim": claim,
                "estimate": r["difference"],
                "ci_low": r["ci_low"],
                "ci_high": r["ci_high"],
                "boot_defined": r["boot_defined"],
                "n_seeds": r["n_seeds"],
            }
        )
    return pd.DataFrame(rows, columns=CONFIRMATION_COLUMNS)


def write_confirmation(results: pd.DataFrame, out_dir: str | Path) -> Path:
    """``confirmation.csv`` in ``out_dir`` (atomically): the report reads it from there."""
    return write_csv_atomic(results[CONFIRMATION_COLUMNS], Path(out_dir) / CONFIRMATION_FILE)


def read_confirmation(out_dir: str | Path) -> pd.DataFrame | None:
    """``confirmation.csv`` of ``out_dir``, or None where the confirmation has not run."""
    path = Path(out_dir) / CONFIRMATION_FILE
    return pd.read_csv(path) if path.is_file() else None


def held(claim: pd.Series, fresh: pd.Series | None) -> str:
    """Whether a claim held on fresh seeds (the module docstring's rule): "held", "not held",
    "not run" (no fresh comparison), "not measured on fresh seeds" (no fresh interval), or
    :data:`NOTHING_TO_CHECK` (the claim itself was not measured)."""
    verdict = claim["verdict"]
    if verdict == NOT_MEASURED:
        return NOTHING_TO_CHECK
    if fresh is None:
        return NOT_RUN
    est, low, high = fresh["estimate"], fresh["ci_low"], fresh["ci_high"]
    if not all(is_finite_number(x) for x in (est, low, high)):
        return "not measured on fresh seeds"
    if verdict == BEATS:
        ok = low > 0
    elif verdict == WORSE:
        ok = high < 0
    else:
        bound = claim["largest_open"]
        ok = low <= 0 <= high and is_finite_number(bound) and abs(est) <= bound
    return "held" if ok else "not held"


def held_on_fresh_seeds(
    claims: pd.DataFrame, confirmation_results: pd.DataFrame | None
) -> pd.DataFrame:
    """``claims`` with each claim's fresh comparison (``fresh_*`` from
    ``confirmation_results``, :func:`confirmation_results`' columns; None: not run) and
    ``held`` (:func:`held`)."""
    out = claims.copy()
    fresh = (
        confirmation_results.set_index("claim")
        if confirmation_results is not None and len(confirmation_results)
        else None
    )
    for i, claim in out.iterrows():
        row = (
            fresh.loc[claim["claim"]]
            if fresh is not None and claim["claim"] in fresh.index
            else None
        )
        if row is not None:
            out.loc[i, "fresh_estimate"] = row["estimate"]
            out.loc[i, "fresh_ci_low"] = row["ci_low"]
            out.loc[i, "fresh_ci_high"] = row["ci_high"]
            out.loc[i, "fresh_n_seeds"] = row["n_seeds"]
        out.loc[i, "held"] = held(claim, row)
        out.loc[i, "fresh_statement"] = fresh_words(out.loc[i])
    return out


def fresh_words(claim: pd.Series) -> str:
    """The Findings' "held on fresh seeds" cell: the verdict, then the fresh estimate and its
    interval on how many seeds."""
    verdict = str(claim["held"])
    if not is_finite_number(claim.get("fresh_estimate")):
        return verdict
    interval = (
        f" [{fmt(claim['fresh_ci_low'], DIFFERENCE)}, {fmt(claim['fresh_ci_high'], DIFFERENCE)}]"
        if is_finite_number(claim.get("fresh_ci_low"))
        else ""
    )
    n = claim.get("fresh_n_seeds")
    seeds = f" on {int(n)} fresh seeds" if is_finite_number(n) else ""
    return f"{verdict}: {fmt(claim['fresh_estimate'], DIFFERENCE)}{interval}{seeds}"


def write_claims(claims: pd.DataFrame, out_dir: str | Path) -> Path:
    """``claims.csv`` in ``out_dir``, atomically."""
    return write_csv_atomic(claims[COLUMNS], Path(out_dir) / CLAIMS_FILE)


def read_claims(out_dir: str | Path) -> pd.DataFrame:
    """``claims.csv`` of ``out_dir`` (as :func:`write_report
    <shiv.experiments.report.document.write_report>` left it), its text columns as text."""
    text = ["claim", "domain", "kind", "compared", "selector", "ablation", "artifact", "family"]
    text += ["verdict", "statement", "held", "fresh_statement"]
    frame = pd.read_csv(Path(out_dir) / CLAIMS_FILE, dtype={c: str for c in text})
    frame[text] = frame[text].fillna("")
    return frame


__all__ = [
    "CONFIRMATION_SEEDS",
    "claims",
    "confirmation_plan",
    "confirmation_results",
    "held",
    "held_on_fresh_seeds",
    "plan_runs",
    "read_claims",
    "read_confirmation",
    "write_claims",
    "write_confirmation",
]
