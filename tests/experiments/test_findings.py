"""REPORT.md opens with the Findings, every number read from ``summary.csv`` or
``ablations.csv``: per domain a table of its claims (only family-wise verdicts make one), then
every comparison with both its intervals; the equal-budget rows another stage writes are read
by name when present and reported as "not run" when absent. Synthetic summary frames, no
runs: fast."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from shiv.experiments.artifacts.learning_curve import LEARNING_CURVE
from shiv.experiments.artifacts.outcomes import audit_rows
from shiv.experiments.registry import BY_NAME, LEARNING_CURVES, NAN, Quantity
from shiv.experiments.report.ablations import COLUMNS as ABLATION_COLUMNS
from shiv.experiments.report.document import write_report
from shiv.experiments.report.findings import findings_section
from shiv.experiments.report.summary import COLUMNS

DOMAIN_VALUES = {
    # quantity suffix -> (ours, ci_low, ci_high)
    "query_reduction": (0.634, 0.512, 0.705),
    "headline_level": (0.95, NAN, NAN),
    "shiv_minus_random": (-0.005, -0.029, 0.013),
    "audit_risky_rate": (0.09, 0.07, 0.11),
    "audit_enrichment_outside_g_s": (2.14, 1.81, 2.52),
    "audit_enrichment_inside_g_r": (0.91, 0.62, 1.2),
    "audit_enrichment_both": (NAN, NAN, NAN),
}
#: The family-wise interval of SHIV against random at its own budget.
OWN_FAMILY = (-0.04, 0.03)
#: needle's equal-budget rows, (ours, ci_low, ci_high, family_ci_low, family_ci_high): at 5 %
#: SHIV (code B) beats random family-wise, and random beats the committee on its interval
#: alone but not family-wise; at 15 % none differs; 40 % has no row at all.
BUDGET_VALUES = {
    (5, "novelty"): (0.02, -0.01, 0.05, -0.03, 0.07),
    (5, "shiv"): (0.01, -0.02, 0.04, -0.04, 0.06),
    (5, "shiv_code_b"): (0.117, 0.081, 0.163, 0.05, 0.19),
    (5, "qbc"): (-0.03, -0.06, -0.01, -0.08, 0.02),
    (15, "novelty"): (0.004, -0.02, 0.03, -0.05, 0.06),
    (15, "shiv"): (-0.01, -0.04, 0.02, -0.07, 0.05),
}


def summary_frame(budgets: bool = True, families: bool = True) -> pd.DataFrame:
    """Every learning-curve quantity of the three domains, the needle's equal-budget rows
    (``budgets``) and Fig. 6's mean miss rates over the budgets; with ``families``, the
    comparisons' family-wise intervals."""
    rows = []
    for name in LEARNING_CURVES:
        entry = BY_NAME[name]
        for q in LEARNING_CURVE.quantities(entry):
            suffix = q.name.removeprefix(f"{entry.prefix}_")
            row = q.row(name, *DOMAIN_VALUES.get(suffix, (NAN, NAN, NAN)))
            if suffix == "shiv_minus_random" and families:
                row |= {"family_ci_low": OWN_FAMILY[0], "family_ci_high": OWN_FAMILY[1]}
                row |= {"family": f"{entry.prefix}_matched_control", "family_size": 2}
            rows.append(row)
    if budgets:
        for (b, selector), (*values, f_low, f_high) in BUDGET_VALUES.items():
            q = Quantity(
                f"needle_budget_{b}_{selector}_minus_random", "normalised performance difference"
            )
            row = q.row("budget_needle", *values)
            if families:
                row |= {"family_ci_low": f_low, "family_ci_high": f_high}
                row |= {"family": "needle_equal_budget", "family_size": 6}
            rows.append(row)
    for selector, values in {
        "confidence": (40.1, 38.0, 42.2),
        "shiv": (47.0, 45.0, 49.0),
        "random": (58.3, NAN, NAN),
    }.items():
        rows.append(
            Quantity(f"fig6_miss_auc_{selector}", "percent").row("fig6_query_selection", *values)
        )
    summary = pd.DataFrame(rows)
    summary["scale"] = "paper"
    for column in COLUMNS:
        if column not in summary:
            summary[column] = "" if column == "family" else NAN
    return summary[COLUMNS]


def ablation_frame() -> pd.DataFrame:
    row = dict.fromkeys(ABLATION_COLUMNS, NAN)
    row |= {"ablation": "needle_carve_out_code_b", "artifact": "fig5_needle", "n_seeds": 10}
    default = row | {"variant": "default", "shiv_minus_random": 0.03, "random_ci_low": -0.01}
    default |= {"random_ci_high": 0.07, "random_verdict": "no difference"}
    ablated = row | {"variant": "ablation", "shiv_minus_random": 0.117}
    ablated |= {"random_ci_low": 0.081, "random_ci_high": 0.163}
    ablated |= {"random_verdict": "SHIV beats random", "random_family": "needle_matched_control"}
    ablated |= {"random_family_ci_low": 0.06, "random_family_ci_high": 0.17}
    ablated |= {"random_family_verdict": "SHIV beats random", "random_n_seeds": 10}
    return pd.DataFrame([default, ablated], columns=ABLATION_COLUMNS)


def section(text: str, domain: str) -> str:
    """A domain's Findings: from its heading to the next."""
    start = text.index(f"### {domain}")
    rest = text[start + 4 :]
    ends = [i for i in (rest.find("\n### "), rest.find("\n## ")) if i >= 0]
    return rest[: min(ends)] if ends else rest


def claim_rows(text: str) -> list[list[str]]:
    """The cells of a domain's claims table (the first table of its section)."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| compared |"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def test_the_report_opens_with_the_findings_read_from_summary_csv(tmp_path):
    summary_frame().to_csv(tmp_path / "summary.csv", index=False)
    summary = pd.read_csv(tmp_path / "summary.csv", keep_default_na=False, na_values=[""])
    text = write_report(tmp_path, summary, {}, "paper", ablation_frame()).read_text()
    headings = [line for line in text.splitlines() if line.startswith("#")]
    assert headings[0].startswith("# ") and headings[1] == "## Findings"
    assert headings[2:6] == [
        "### Driving (Fig. 3)",
        "### Grasping (Fig. 4)",
        "### Needle (Fig. 5)",
        "### Fig. 6 (query selection on driving, equal budgets)",
    ]
    assert headings[6] == "## Summary"
    needle = section(text, "Needle")
    # a number of the text, parsed back, is the summary row's (as the report rounds it)
    found = re.search(r"SHIV asks ([\d.]+) % \[([\d.]+) %, ([\d.]+) %\] fewer labels", needle)
    assert found is not None
    row = summary.set_index("quantity").loc["needle_query_reduction"]
    for printed, value in zip(found.groups(), row[["ours", "ci_low", "ci_high"]], strict=True):
        assert float(printed) == pytest.approx(100 * value, abs=0.05)
    assert "normalised performance 0.95" in needle
    own = claim_rows(needle)[0]
    assert own[:4] == [
        "SHIV vs random asking as many states at every iteration (SHIV's own budget)",
        "-0.005",
        "[-0.040, +0.030]",
        "no difference larger than +0.040 either way",
    ]
    assert own[4] == "not run"  # the confirmation has not run
    assert "nan" not in text.lower().replace("n/a", "")
    # claims.csv beside it, one row per claim, the same verdicts
    claims = pd.read_csv(tmp_path / "claims.csv")
    assert list(claims["claim"][claims["domain"] == "needle"]) == [
        "needle_shiv_minus_random",
        "needle_budget_5_shiv_code_b_minus_random",
        "ablation_needle_carve_out_code_b_shiv_minus_random",
    ]
    assert set(claims["held"]) <= {"not run", "nothing to check (not measured)"}


def test_each_domain_opens_with_its_claims_and_only_family_wise_verdicts_make_one():
    needle = section(findings_section(summary_frame(), ablation_frame()), "Needle")
    rows = claim_rows(needle)
    assert [r[0] for r in rows] == [
        "SHIV vs random asking as many states at every iteration (SHIV's own budget)",
        "SHIV (authors' code B) vs random at 5 % of each roll-out",
        "SHIV vs its matched random control under `needle_carve_out_code_b` (authors' code (B))",
    ]
    assert rows[1][1:4] == [
        "+0.117",
        "[+0.050, +0.190]",
        "SHIV (authors' code B) beats random at 5 %",
    ]
    assert rows[2][3] == "SHIV beats random under needle_carve_out_code_b"
    # the committee's own interval excludes zero, its family's does not: not a claim, counted
    assert "Query by committee" not in "\n".join(r[0] for r in rows)
    assert (
        "Family-wise, 1 of the 6 equal-budget comparisons (1 more on their own intervals alone, "
        "not claims) and 1 of the 1 ablation readings differ from random"
    ) in needle
    # every comparison, collapsed, with both intervals and the bound of each "no difference"
    details = needle[needle.index("<details>") : needle.index("</details>")]
    assert (
        "| Query by committee at 5 % | -0.030 | [-0.060, -0.010] | [-0.080, +0.020] "
        "| no difference larger than +0.080 either way |"
    ) in details
    assert "| One-class SVM at 15 % | +0.004 | [-0.020, +0.030] | [-0.050, +0.060] " in details
    assert details.count("no difference larger than") == 6  # SHIV's own, 5 at equal budgets


def test_without_family_wise_intervals_no_claim_is_made():
    needle = section(findings_section(summary_frame(families=False)), "Needle")
    rows = claim_rows(needle)
    assert len(rows) == 1  # SHIV at its own budget, always
    assert rows[0][2:5] == ["n/a", "not measured", "nothing to check (not measured)"]
    details = needle[needle.index("<details>") :]
    assert "SHIV (authors' code B) beats random on its own interval alone (no family-wise" in (
        details
    )


def test_absent_equal_budget_rows_say_not_run_rather_than_fail():
    text = findings_section(summary_frame(budgets=False))
    for domain in ("Driving", "Grasping", "Needle"):
        assert "No selector was compared with random at equal budgets or under an ablation" in (
            section(text, domain)
        )
    # nothing measured at all: every sentence says so, none fails
    empty = summary_frame(budgets=False)
    empty[["ours", "ci_low", "ci_high"]] = NAN
    text = findings_section(empty)
    needle = section(text, "Needle")
    assert "SHIV against DAgger: not measured (`needle_query_reduction`)" in needle
    assert claim_rows(needle)[0][1:4] == ["n/a", "[-0.040, +0.030]", "not measured"]
    assert "The audit: not measured (no audited runs)" in needle
    assert "Not measured (`fig6_miss_auc_<selector>`)" in text
    # rows absent (artifacts not in this summary): not run
    text = findings_section(empty[empty["artifact"] == "fig5_needle"])
    assert "SHIV against DAgger: not run (`driving_query_reduction`)" in text
    assert "The audit: not run (`driving_audit_risky_rate`)" in text
    assert "Not run (`fig6_miss_auc_<selector>`)" in text


def test_the_audit_says_what_each_flag_reason_was_worth():
    needle = section(findings_section(summary_frame()), "Needle")
    assert "9.0 % [7.0 %, 11.0 %] of SHIV's roll-out states are truly risky" in needle
    assert "g_s's flags (outside g_s only) are 2.1x [1.8x, 2.5x] the base rate (above it)" in (
        needle
    )
    assert "g_r's flags (inside g_r only) are 0.9x [0.6x, 1.2x] the base rate (not dist" in needle
    assert "flags of both (outside g_s and inside g_r): none flagged" in needle


def test_fig6_names_the_selector_missing_fewest_against_random():
    line = section(findings_section(summary_frame()), "Fig. 6")
    assert "Confidence, 40.1 % [38.0 %, 42.2 %]" in line
    assert "against random's 58.3 %" in line and "Confidence beats random" in line


def test_audit_rows_are_the_precision_over_the_base_rate_and_nan_without_an_audit():
    entry = BY_NAME["fig5_needle"]
    rows = []
    for seed in range(4):
        for k in range(3):
            risky = 0.1 * (seed + 1)
            rows.append(
                {
                    "method": "shiv",
                    "seed": seed,
                    "iteration": k,
                    "audit_risky_rate": risky if k < 2 else NAN,
                    "audit_precision_outside_g_s": 2 * risky if k < 2 else NAN,
                    "audit_precision_inside_g_r": NAN,
                    "audit_precision_both": risky * (k + 1) if k < 2 else NAN,
                }
            )
    rows.append({"method": "dagger", "seed": 0, "iteration": 0, "audit_risky_rate": 0.9})
    frame = pd.DataFrame(rows)
    got = {r["quantity"]: r for r in audit_rows(entry, frame)}
    assert got["needle_audit_risky_rate"]["ours"] == pytest.approx(0.25)  # SHIV's only
    gs = got["needle_audit_enrichment_outside_g_s"]
    assert gs["ours"] == pytest.approx(2.0) and gs["ci_low"] == pytest.approx(2.0)
    assert got["needle_audit_enrichment_both"]["ours"] == pytest.approx(1.5)
    assert math.isnan(got["needle_audit_enrichment_inside_g_r"]["ours"])  # never flagged
    no_audit = audit_rows(entry, frame.drop(columns=[c for c in frame if c.startswith("audit")]))
    assert all(np.isnan(r["ours"]) for r in no_audit)
    assert [r["quantity"] for r in no_audit] == list(got)
