"""REPORT.md's opening "Findings": what the reproduction answers about the paper's question,
whether SHIV's *selection* reduces the supervisor's burden, per domain.

Every number is read from a row of ``summary.csv`` (named in the text), ``ablations.csv`` or
``claims.csv`` (:mod:`shiv.experiments.report.claims`), with its 95 % interval; none is typed
here. Each learning-curve domain opens with a table of its claims (SHIV against random at its
own budget, whatever its verdict, then every comparison whose family-wise interval excludes
zero: the estimate, the family-wise interval, the verdict and whether it held on fresh seeds),
then two or three sentences: SHIV's query reduction against DAgger at its headline level (Sec.
VI-A), how many comparisons of each family differ from random family-wise and how many would
on their own interval alone, and what the audit says g_s's and g_r's flags (Eq. 5) were worth
against the base rate of truly risky states. Below them, collapsed, every comparison of the
domain with both its intervals and, for each "no difference", the largest difference it
leaves open. Then Fig. 6's best selector at equal budgets against random.
"""

from __future__ import annotations

import re

import pandas as pd

from shiv.experiments.artifacts.outcomes import AUDIT_REASONS
from shiv.experiments.artifacts.style import label
from shiv.experiments.measures import NO_INTERVAL
from shiv.experiments.numbers import NOT_MEASURED, comparison_words, fmt
from shiv.experiments.registry import ARTIFACTS, BY_NAME, Artifact
from shiv.experiments.report.ablations import BY_NAME as ABLATIONS_BY_NAME
from shiv.experiments.report.ablations import NOT_RUN
from shiv.experiments.report.claims import claims as study_claims
from shiv.params import is_finite_number

#: The per-iteration budgets (percent of a roll-out's states) of the equal-budget curves.
EQUAL_BUDGETS = (5, 15, 40)
#: The selectors compared at equal budgets, in the order the text lists them; rows of other
#: selectors found in ``summary.csv`` follow in the order of their names.
SELECTORS = ("novelty", "shiv", "shiv_code_b", "qbc", "confidence", "ensemble", "safedagger", "knn")
#: How the text names each of SHIV's flag reasons.
REASON_LABELS: dict[str, str] = {
    "outside_g_s": "g_s's flags (outside g_s only)",
    "inside_g_r": "g_r's flags (inside g_r only)",
    "both": "flags of both (outside g_s and inside g_r)",
}
DIFFERENCE = "normalised performance difference"


def _row(summary: pd.DataFrame, quantity: str) -> pd.Series | None:
    """``quantity``'s row of ``summary`` (None if it has none)."""
    rows = summary[summary["quantity"] == quantity]
    return None if rows.empty else rows.iloc[0]


def _measured(row: pd.Series | None) -> bool:
    return row is not None and is_finite_number(row["ours"])


def _interval(low: object, high: object, unit: str) -> str:
    """`` [low, high]`` in ``unit``, or '' without an interval."""
    if not (is_finite_number(low) and is_finite_number(high)):
        return ""
    return f" [{fmt(low, unit)}, {fmt(high, unit)}]"  # type: ignore[arg-type]


def value(row: pd.Series) -> str:
    """A row's value with its interval, as the report prints its unit, e.g. ``+0.117
    [+0.081, +0.163]``."""
    unit = row["unit"]
    return fmt(row["ours"], unit) + _interval(row["ci_low"], row["ci_high"], unit)


def reduction_sentence(summary: pd.DataFrame, prefix: str) -> str:
    """SHIV's query reduction against DAgger at its headline level."""
    row = _row(summary, f"{prefix}_query_reduction")
    level = _row(summary, f"{prefix}_headline_level")
    if row is None:
        return f"SHIV against DAgger: not run (`{prefix}_query_reduction`)"
    if not _measured(row) or not _measured(level):
        if _measured(level):
            return (
                "no query reduction against DAgger is measurable at normalised performance "
                f"{fmt(level['ours'], level['unit'])} (`{prefix}_query_reduction`)"
            )
        return f"SHIV against DAgger: not measured (`{prefix}_query_reduction`)"
    paper = f"; paper: {fmt(row['paper'], row['unit'])}" if is_finite_number(row["paper"]) else ""
    return (
        f"SHIV asks {value(row)} fewer labels than DAgger to reach normalised performance "
        f"{fmt(level['ours'], level['unit'])} (`{prefix}_query_reduction`{paper})"
    )


def budget_rows(summary: pd.DataFrame, prefix: str, budget: int) -> dict[str, pd.Series]:
    """Selector -> its row of ``<prefix>_budget_<budget>_<selector>_minus_random``, in the
    order of :data:`SELECTORS` (others after, by name)."""
    pattern = re.compile(rf"{re.escape(prefix)}_budget_{budget}_(.+)_minus_random")
    found = {
        m.group(1): row
        for _, row in summary.iterrows()
        if (m := pattern.fullmatch(str(row["quantity"]))) is not None
    }
    order = [s for s in SELECTORS if s in found] + sorted(set(found) - set(SELECTORS))
    return {s: found[s] for s in order}


def _cell(low: object, high: object) -> str:
    """``[low, high]`` as a difference, or ``n/a``."""
    if not (is_finite_number(low) and is_finite_number(high)):
        return "n/a"
    return f"[{fmt(low, DIFFERENCE)}, {fmt(high, DIFFERENCE)}]"  # type: ignore[arg-type]


def claims_table(claims: pd.DataFrame) -> str:
    """The Markdown table of one domain's claims: what is compared, the estimate, the
    family-wise interval, the verdict and whether it held on fresh seeds."""
    lines = [
        "| compared | estimate | family-wise 95 % interval | verdict | held on fresh seeds |",
        "|---|---:|---:|---|---|",
    ]
    for _, c in claims.iterrows():
        held = c["fresh_statement"] if isinstance(c.get("fresh_statement"), str) else ""
        lines.append(
            f"| {c['compared']} | {fmt(c['estimate'], DIFFERENCE)} "
            f"| {_cell(c['family_ci_low'], c['family_ci_high'])} | {c['statement']} "
            f"| {held or c['held']} |"
        )
    return "\n".join(lines)


def _excludes_zero(low: object, high: object) -> bool:
    """Whether an interval lies wholly on one side of zero (False without one)."""
    if not (is_finite_number(low) and is_finite_number(high)):
        return False
    return bool(low > 0 or high < 0)  # type: ignore[operator]


def _words(low: object, high: object, alone_low: object, alone_high: object, name: str) -> str:
    """A comparison's verdict on its family-wise interval, or, labelled, on its own."""
    if is_finite_number(low) and is_finite_number(high):
        return comparison_words(low, high, name)  # type: ignore[arg-type]
    alone = comparison_words(alone_low, alone_high, name)  # type: ignore[arg-type]
    if alone == NO_INTERVAL:
        return alone
    return f"{alone} on its own interval alone (no family-wise interval)"


def comparisons(
    summary: pd.DataFrame, prefix: str, ablations: pd.DataFrame | None, artifact: str
) -> list[dict[str, object]]:
    """Every comparison of a domain with random, in the report's order: SHIV at its own
    budget, each equal-budget comparison by budget, each ablation reading; each with its
    estimate, both intervals and its verdict (:func:`_words`)."""
    out: list[dict[str, object]] = []

    def add(group: str, what: str, est: object, alone: tuple, family: tuple, name: str) -> None:
        measured = is_finite_number(est)
        out.append(
            {
                "group": group,
                "compared": what,
                "estimate": est,
                "alone": alone,
                "family": family,
                "verdict": _words(*family, *alone, name) if measured else NOT_MEASURED,
                "measured": measured,
                "differs": measured and _excludes_zero(*family),
                "differs_alone": measured and _excludes_zero(*alone),
            }
        )

    def family_of(row: pd.Series, low: str = "family_ci_low", high: str = "family_ci_high"):
        return (row.get(low, float("nan")), row.get(high, float("nan")))

    own = _row(summary, f"{prefix}_shiv_minus_random")
    if own is not None:
        add(
            "own",
            "SHIV at its own budget",
            own["ours"],
            (own["ci_low"], own["ci_high"]),
            family_of(own),
            "SHIV",
        )
    for b in EQUAL_BUDGETS:
        for selector, r in budget_rows(summary, prefix, b).items():
            add(
                "budget",
                f"{label(selector)} at {b} %",
                r["ours"],
                (r["ci_low"], r["ci_high"]),
                family_of(r),
                label(selector),
            )
    if ablations is not None and len(ablations) and "shiv_minus_random" in ablations:
        rows = ablations[(ablations["artifact"] == artifact) & (ablations["variant"] == "ablation")]
        for _, r in rows.iterrows():
            if r["random_verdict"] == NOT_RUN:
                continue
            source = (
                ABLATIONS_BY_NAME[r["ablation"]].source
                if r["ablation"] in ABLATIONS_BY_NAME
                else ""
            )
            add(
                "ablation",
                f"`{r['ablation']}`" + (f" ({source})" if source else ""),
                r["shiv_minus_random"],
                (r["random_ci_low"], r["random_ci_high"]),
                family_of(r, "random_family_ci_low", "random_family_ci_high"),
                "SHIV",
            )
    return out


def comparisons_table(rows: list[dict[str, object]]) -> str:
    """The collapsed table below a domain's claims: every comparison with both intervals."""
    lines = [
        "| compared with random | estimate | 95 % interval (this comparison alone) "
        "| family-wise 95 % interval | verdict (family-wise) |",
        "|---|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['compared']} | {fmt(r['estimate'], DIFFERENCE)} | {_cell(*r['alone'])} "
            f"| {_cell(*r['family'])} | {r['verdict']} |"
        )
    return "\n".join(lines)


def counts_sentence(rows: list[dict[str, object]]) -> str:
    """How many comparisons of each family differ from random family-wise, and how many would
    on their own interval alone."""
    parts = []
    for group, name in (("budget", "equal-budget comparisons"), ("ablation", "ablation readings")):
        of = [r for r in rows if r["group"] == group]
        if not of:
            continue
        measured = [r for r in of if r["measured"]]
        differ = [r for r in measured if r["differs"]]
        alone = [r for r in measured if r["differs_alone"] and not r["differs"]]
        text = f"{len(differ)} of the {len(of)} {name}"
        if len(measured) < len(of):
            text += f" ({len(of) - len(measured)} not measured)"
        if alone:
            text += f" ({len(alone)} more on their own intervals alone, not claims)"
        parts.append(text)
    if not parts:
        return "No selector was compared with random at equal budgets or under an ablation"
    return (
        "Family-wise, "
        + " and ".join(parts)
        + " differ from random; every other comparison finds no difference larger than "
        "the bound its family-wise interval leaves open (below)"
    )


def readings_sentence(claims: pd.DataFrame, domain: str) -> str:
    """Whether SHIV's verdict against random at its own budget changes under the domain's
    readings of that comparison (another supervisor, every iteration run): '' if none ran."""
    mine = claims[(claims["domain"] == domain) & (claims["kind"] == "own_budget")]
    own = mine[mine["ablation"].fillna("").astype(str) == ""]
    readings = mine[mine["ablation"].fillna("").astype(str) != ""]
    if own.empty or readings.empty:
        return ""
    base = own.iloc[0]
    parts = []
    for _, r in readings.iterrows():
        ablation = ABLATIONS_BY_NAME.get(str(r["ablation"]))
        what = ablation.source if ablation is not None and ablation.source else r["ablation"]
        if r["verdict"] == NOT_MEASURED or base["verdict"] == NOT_MEASURED:
            change = "cannot be compared (not measured)"
        elif r["verdict"] == base["verdict"]:
            change = f"the same verdict as the default's ({base['verdict']})"
        else:
            change = f"another verdict than the default's ({r['verdict']}, not {base['verdict']})"
        parts.append(f"under `{r['ablation']}` ({what}) SHIV against random gives {change}")
    return "; ".join(parts)


def _against_base_rate(row: pd.Series) -> str:
    """Where an enrichment's interval lies against 1, the base rate."""
    low, high = row["ci_low"], row["ci_high"]
    if not (is_finite_number(low) and is_finite_number(high)):
        return NO_INTERVAL
    if low > 1:
        return "above it"
    if high < 1:
        return "below it"
    return "not distinguishable from it"


def audit_sentence(summary: pd.DataFrame, prefix: str) -> str:
    """SHIV's base rate of truly risky states and each flag reason's enrichment over it."""
    rate = _row(summary, f"{prefix}_audit_risky_rate")
    if not _measured(rate):
        done = "not run" if rate is None else "not measured (no audited runs)"
        return f"the audit: {done} (`{prefix}_audit_risky_rate`)"
    parts = []
    for reason in AUDIT_REASONS:
        row = _row(summary, f"{prefix}_audit_enrichment_{reason}")
        name = REASON_LABELS.get(reason, reason)
        if not _measured(row):
            parts.append(f"{name}: none flagged")
            continue
        parts.append(f"{name} are {value(row)} the base rate ({_against_base_rate(row)})")
    return (
        f"the audit: {value(rate)} of SHIV's roll-out states are truly risky "
        f"(`{prefix}_audit_risky_rate`); "
        + ", ".join(parts)
        + f" (`{prefix}_audit_enrichment_<reason>`)"
    )


def domain_finding(
    summary: pd.DataFrame,
    entry: Artifact,
    ablations: pd.DataFrame | None,
    claims: pd.DataFrame | None = None,
) -> str:
    """One domain's Findings: its claims' table, two or three sentences, and every comparison
    (collapsed)."""
    d = entry.prefix
    figure = entry.title.split(":")[0]
    claims = study_claims(summary, ablations) if claims is None else claims
    mine = claims[claims["domain"] == d]
    rows = comparisons(summary, d, ablations, entry.name)
    sentences = [reduction_sentence(summary, d), counts_sentence(rows)]
    if readings := readings_sentence(claims, d):
        sentences.append(readings)
    sentences.append(audit_sentence(summary, d))
    body = ". ".join(s[0].upper() + s[1:] for s in sentences) + "."
    parts = [f"### {entry.domain.capitalize()} ({figure})", "", claims_table(mine), "", body]
    if rows:
        parts += [
            "",
            "<details><summary>Every comparison of the domain with random, with its interval "
            "alone and its family's</summary>",
            "",
            comparisons_table(rows),
            "",
            "</details>",
        ]
    return "\n".join(parts) + "\n"


def fig6_finding(summary: pd.DataFrame, entry: Artifact = BY_NAME["fig6_query_selection"]) -> str:
    """Fig. 6: the selector missing fewest truly risky states over the budgets, against random."""
    p = entry.prefix
    random = _row(summary, f"{p}_miss_auc_random")
    rows = {s: _row(summary, f"{p}_miss_auc_{s}") for s in entry.selectors}
    rows = {s: r for s, r in rows.items() if _measured(r)}
    head = f"### {entry.title.split(':')[0]} (query selection on driving, equal budgets)\n\n"
    if not rows or not _measured(random):
        done = "Not run" if random is None else "Not measured"
        return head + f"{done} (`{p}_miss_auc_<selector>`)."
    best = min(rows, key=lambda s: float(rows[s]["ours"]))
    r, best_label = rows[best], label(best)
    low, high = random["ours"] - r["ci_high"], random["ours"] - r["ci_low"]
    return head + (
        f"Fewest truly risky states missed, averaged over the budgets: {best_label}, {value(r)} "
        f"(`{r['quantity']}`) against random's {fmt(random['ours'], random['unit'])} "
        f"(`{p}_miss_auc_random`): "
        f"{comparison_words(low, high, best_label, unit='percentage points')} (on this "
        "interval alone: Fig. 6's comparisons form no family)."
    )


def findings_section(
    summary: pd.DataFrame,
    ablations: pd.DataFrame | None = None,
    claims: pd.DataFrame | None = None,
) -> str:
    """The "## Findings" section: per learning-curve domain its claims and what they rest on
    (:func:`domain_finding`), then Fig. 6. ``claims`` (:func:`shiv.experiments.report.claims.
    claims`, with whether each held on fresh seeds) default to those of ``summary`` and
    ``ablations``, none of them checked ("not run")."""
    scale = str(summary["scale"].iloc[0]) if "scale" in summary and len(summary) else "paper"
    claims = study_claims(summary, ablations) if claims is None else claims
    lines = [
        "## Findings",
        "",
        "The paper's question: does SHIV's *selection* reduce the supervisor's burden, beyond "
        "asking fewer states? Each domain opens with its claims: SHIV against random at its "
        "own budget (the paper's comparison, whatever its verdict), then every comparison with "
        "random whose family-wise 95 % interval excludes zero (the families: see the opening "
        "paragraph), each with whether it held on fresh evaluation seeds, disjoint from the "
        "study's (`claims.csv`). A comparison is positive where the selector's policies come "
        'closer to the supervisor for the same labels; "no difference larger than x either '
        'way" is what its family-wise interval rules out. Every number is a row of '
        "`summary.csv` (named), `ablations.csv` or `claims.csv`.",
        "",
    ]
    if scale != "paper":
        lines += [f"At `scale={scale}` these check the pipeline; they are not findings.", ""]
    for entry in ARTIFACTS:
        if entry.kind == "learning_curve":
            lines.append(domain_finding(summary, entry, ablations, claims))
    lines.append(fig6_finding(summary))
    return "\n".join(lines) + "\n"
