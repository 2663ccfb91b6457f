"""REPORT.md's opening "Findings": what the reproduction answers about the paper's question,
whether SHIV's *selection* reduces the supervisor's burden, per domain.

Every number is read from a row of ``summary.csv`` (named in the text) or of
``ablations.csv``, with its 95 % interval; none is typed here. Per learning-curve domain:
SHIV's query reduction against DAgger at its headline level (Sec. VI-A); SHIV against a
random selector asking as many states at every iteration (its own budget); every selector
against random at equal budgets (``<domain>_budget_<b>_<selector>_minus_random``, rows that
exist only where the equal-budget sweeps ran: "not run" otherwise), which is best at each
budget and whether any beats random; what the audit says g_s's and g_r's flags (Eq. 5) were
worth against the base rate of truly risky states; and each ablation reading against its own
matched random control. Then Fig. 6's best selector at equal budgets against random.
"""

from __future__ import annotations

import re

import pandas as pd

from shiv.experiments.artifacts.outcomes import AUDIT_REASONS
from shiv.experiments.artifacts.style import label
from shiv.experiments.measures import NO_INTERVAL, verdict_against
from shiv.experiments.numbers import fmt
from shiv.experiments.registry import ARTIFACTS, BY_NAME, Artifact
from shiv.experiments.report.ablations import BY_NAME as ABLATIONS_BY_NAME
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


def own_budget_sentence(summary: pd.DataFrame, prefix: str) -> str:
    """SHIV against the random control asking as many states at every iteration."""
    row = _row(summary, f"{prefix}_shiv_minus_random")
    if not _measured(row):
        done = "not run" if row is None else "not measured"
        return f"against random at SHIV's own budget: {done} (`{prefix}_shiv_minus_random`)"
    return (
        "against a random selector asking as many states at every iteration, SHIV's normalised "
        f"performance differs by {value(row)} (`{prefix}_shiv_minus_random`): "
        f"{verdict_against(row['ci_low'], row['ci_high'], 'SHIV', 'random')}"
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


def against_random(low: object, high: object) -> str:
    """Which side of 0 an interval of (selector - random) lies on, in a few words."""
    if not (is_finite_number(low) and is_finite_number(high)):
        return NO_INTERVAL
    if low > 0:  # type: ignore[operator]
        return "beats random"
    if high < 0:  # type: ignore[operator]
        return "below random"
    return "no difference from random measurable"


def equal_budget_sentence(summary: pd.DataFrame, prefix: str) -> str:
    """At each equal budget: the best selector against random, and which beat random."""
    budgets = ", ".join(f"{b}" for b in EQUAL_BUDGETS)
    if not any(budget_rows(summary, prefix, b) for b in EQUAL_BUDGETS):
        return f"at equal budgets ({budgets} % of each roll-out): not run"
    parts = []
    for b in EQUAL_BUDGETS:
        present = budget_rows(summary, prefix, b)
        rows = {s: r for s, r in present.items() if _measured(r)}
        if not rows:
            parts.append(f"at {b} %: {'not measured' if present else 'not run'}")
            continue
        best = max(rows, key=lambda s: float(rows[s]["ours"]))
        best_label = label(best)
        r = rows[best]
        beating = [label(s) for s, x in rows.items() if x["ci_low"] > 0]
        others = (
            f"{len(beating)} of {len(rows)} selectors beat random ({', '.join(beating)})"
            if beating
            else f"no selector of {len(rows)} beats random"
        )
        parts.append(
            f"at {b} %: best {best_label}, {value(r)}, {against_random(r['ci_low'], r['ci_high'])} "
            f"(`{r['quantity']}`); {others}"
        )
    return (
        "at equal budgets (every selector and random ask the same share of each roll-out; "
        "normalised performance minus random's, paired by seed, mean over the online "
        "iterations): " + "; ".join(parts)
    )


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


def ablation_sentence(ablations: pd.DataFrame | None, artifact: str) -> str:
    """Each ablation reading of ``artifact`` against its own matched random control ('' if
    none has one)."""
    if ablations is None or ablations.empty or "shiv_minus_random" not in ablations:
        return ""
    rows = ablations[(ablations["artifact"] == artifact) & (ablations["variant"] == "ablation")]
    parts = []
    for _, r in rows.iterrows():
        if not is_finite_number(r["shiv_minus_random"]):
            continue
        source = (
            ABLATIONS_BY_NAME[r["ablation"]].source if r["ablation"] in ABLATIONS_BY_NAME else ""
        )
        name = f"`{r['ablation']}`" + (f" ({source})" if source else "")
        diff = fmt(r["shiv_minus_random"], DIFFERENCE)
        parts.append(
            f"{name} {diff}{_interval(r['random_ci_low'], r['random_ci_high'], DIFFERENCE)}: "
            f"{r['random_verdict']}"
        )
    if not parts:
        return ""
    return (
        "each reading of the ablation table against its own matched random control: "
        + "; ".join(parts)
    )


def domain_finding(summary: pd.DataFrame, entry: Artifact, ablations: pd.DataFrame | None) -> str:
    """One domain's bullet."""
    d = entry.prefix
    sentences = [
        reduction_sentence(summary, d),
        own_budget_sentence(summary, d),
        equal_budget_sentence(summary, d),
        audit_sentence(summary, d),
    ]
    if text := ablation_sentence(ablations, entry.name):
        sentences.append(text)
    figure = entry.title.split(":")[0]
    body = ". ".join(s[0].upper() + s[1:] for s in sentences)
    return f"- **{entry.domain.capitalize()}** ({figure}). {body}."


def fig6_finding(summary: pd.DataFrame, entry: Artifact = BY_NAME["fig6_query_selection"]) -> str:
    """Fig. 6: the selector missing fewest truly risky states over the budgets, against random."""
    p = entry.prefix
    random = _row(summary, f"{p}_miss_auc_random")
    rows = {s: _row(summary, f"{p}_miss_auc_{s}") for s in entry.selectors}
    rows = {s: r for s, r in rows.items() if _measured(r)}
    head = f"- **{entry.title.split(':')[0]}** (query selection on driving, equal budgets). "
    if not rows or not _measured(random):
        done = "Not run" if random is None else "Not measured"
        return head + f"{done} (`{p}_miss_auc_<selector>`)."
    best = min(rows, key=lambda s: float(rows[s]["ours"]))
    r, best_label = rows[best], label(best)
    low, high = random["ours"] - r["ci_high"], random["ours"] - r["ci_low"]
    return head + (
        f"Fewest truly risky states missed, averaged over the budgets: {best_label}, {value(r)} "
        f"(`{r['quantity']}`) against random's {fmt(random['ours'], random['unit'])} "
        f"(`{p}_miss_auc_random`): {verdict_against(low, high, best_label, 'random')}."
    )


def findings_section(summary: pd.DataFrame, ablations: pd.DataFrame | None = None) -> str:
    """The "## Findings" section: one bullet per learning-curve domain, then Fig. 6."""
    scale = str(summary["scale"].iloc[0]) if "scale" in summary and len(summary) else "paper"
    lines = [
        "## Findings",
        "",
        "The paper's question: does SHIV's *selection* reduce the supervisor's burden, beyond "
        "asking fewer states? Every number below is a row of `summary.csv` (named) or of "
        "`ablations.csv`, with its 95 % interval; a comparison with random is positive "
        "where the selector's policies come closer to the supervisor for the same labels.",
        "",
    ]
    if scale != "paper":
        lines += [f"At `scale={scale}` these check the pipeline; they are not findings.", ""]
    for entry in ARTIFACTS:
        if entry.kind == "learning_curve":
            lines.append(domain_finding(summary, entry, ablations))
    lines.append(fig6_finding(summary))
    return "\n".join(lines) + "\n"
